"""Co-rotational linear tetrahedra (Tanner 2001 §3: Mᵉ = ∫ρNᵀN dV, Kᵉ = ∫BᵀEB dV, Cᵉ = ∫μNᵀN dV).

Formulation
-----------
Four-node tetrahedra with linear shape functions N_a, 3 translational DOFs per node
(world axes), isotropic linear elasticity (Young's modulus E, Poisson's ratio ν,
Lamé λ = Eν/((1+ν)(1−2ν)), μ = E/(2(1+ν))).  The object is carried metres across the field
and turned by the robots: strains stay small, rigid motions are large.  A purely linear
element (f = Kₑ(x − X)) would see a rigid rotation as a large strain and produce spurious
forces; the co-rotational formulation (Müller & Gross 2004, Irving et al. 2004) removes the
element's rigid rotation first:

* deformation gradient, constant per element:  F = Ds Dm⁻¹ = Σ_a x_a ⊗ g_a, with Ds, Dm the
  current/reference edge matrices [x1−x0, x2−x0, x3−x0] and g_a = ∇_X N_a the reference
  shape-function gradients [1/m];
* element rotation R from the polar decomposition F = R S (R proper orthogonal, S symmetric);
  R is the rotation that makes Rᵀ F symmetric, i.e. the best rotation in the least-squares
  sense (min ‖F − R‖_F), so it removes exactly the rigid part and nothing else;
* co-rotated displacement u_a = Rᵀ x_a − X_a, elastic force f_e = R Kₑ u (world axes).
  Because Σ_a g_a = 0, Kₑ annihilates any uniform shift of u, so the translation part of
  Rᵀ x − X drops out (the "shift so rigid motion gives zero" is implicit and exact).  In
  stress form, Kₑ u = V Bᵀ D B u gives f_a = V R σ(ε) g_a with the co-rotated small strain
  ε = sym(Rᵀ F) − I = S − I and σ = λ tr(ε) I + 2 μ ε (exactly the same numbers, 12× cheaper
  than the 12×12 product).  For a rigid motion x = Q X + t, F = Q, R = Q, ε = 0: zero force
  for any size of rotation.  Since σ commutes with S, R σ Fᵀ = R σ S Rᵀ is symmetric and the
  element force has zero resultant and zero moment about any point: linear and angular
  momentum are conserved exactly.

Robustness: R is computed with a vectorised Newton iteration X ← ½(γX + γ⁻¹X⁻ᵀ) from X = F
(Higham 1986; determinant scaling γ in the first step), which converges quadratically to the
orthogonal polar factor; the stopping rule uses det X − 1 ≥ ‖X − R‖₂ (see :func:`_polar`) and
leaves an error ≤ 1e-15 (2 steps at strains ≲ 1e-4, 3 up to ~1e-2, 4 at 0.1).  Elements with
det F ≤ 1e-6 (inverted, flat, or nearly so) and any element not converged after 30 steps use
a batched SVD F = U Σ Vᵀ instead, with the reflection fix of Irving et al. (2004): if
det(U Vᵀ) < 0 the column of U belonging to the smallest singular value is negated, so R is
always a proper rotation and S = Rᵀ F gets a negative principal stretch; the resulting
strain ε = S − I is strongly compressive along that direction and the elastic force pushes
the element back through the flat state instead of letting it settle as a mirror image.

Tangent: K = Σ_e R Kₑ Rᵀ (blocks V[λ h_a h_bᵀ + μ h_b h_aᵀ + μ (g_a·g_b) I], h_a = R g_a).
The geometric term from the variation of R, (∂R/∂x) Kₑ u, is omitted: it is of relative size
|ε| (zero in the reference and in any rigidly moved stress-free state), so K is symmetric and
exact to O(ε) — measured ‖K d − FD‖/‖K d‖ ≈ 3e-9 at ε = 0 (FD noise), ≈ 0.2 ε at strain ε.
The force itself is exact and conservative: f_elastic = ∂W/∂x of :meth:`strain_energy`.

Damping (deformation rate only): the element velocity field is linear,
v(x) = v̄ + L (x − x̄) with L = Ḟ F⁻¹ = Σ_a v_a ⊗ n_a, n_a = F⁻ᵀ g_a the spatial gradients.
Its rigid-body part, translation v̄ plus a spin ω × (x − x̄), is removed before Rayleigh
damping is applied:

* β Kₑ acts on the rate of deformation d = sym(L): the spin skew(L) drops out exactly for
  any rigid field, the viscous stress is τ = β(λ tr(d) I + 2μ d) and f_a = V τ n_a.  Since
  n_a = R S⁻¹ g_a, this is β R Kₑ Rᵀ applied to the co-rotated deformation rate up to
  O(ε), and exactly β Kₑ in the reference configuration.  C_β = β Σ V Ñᵀ D Ñ.
* α Mₑ acts on the nodal deformation velocities v_a − v̄ − ω_e × r_a, with the best-fit
  (least-squares) element spin ω_e = J⁻¹ Σ_a r_a × (v_a − v̄), J = Σ_a(|r_a|² I − r_a r_aᵀ),
  r_a = x_a − x̄ in the current configuration: f = α Mₑ Q v where Q is the orthogonal
  projector onto the complement of the element's six current rigid velocity fields.  As
  Mₑ Q = c Q (c = ρV/20 for the consistent Mₑ = c(I + 11ᵀ)⊗I₃, ρV/4 for the lumped one,
  ``damping_mass``), C_α = α c Q, symmetric.

Hence f_damping = C v exactly, C is symmetric positive semi-definite (dissipative), it is
zero on every rigid velocity field of the current configuration (uniform drift, rigid spin
of any rate about any axis — also while the body carries a strain), the damping force has
zero resultant and zero moment (momentum-conserving), and a vibrating element is damped:
in the reference configuration f_damping = (α Mₑ + β Kₑ) v for any v orthogonal to the
element's rigid modes.

Caveat on α: restricted to each element's own deformation velocity, it is *not* classical
mass-proportional damping of the global modes.  In a smooth mode every element moves almost
rigidly, so the α part gives modal damping of order α (h/λ_mode)²: for the first bending mode
of the 1 × 0.15 × 0.1 m beam of the tests, α = 100 s⁻¹ gives ζ ≈ 1.6e-7 … 4.8e-8 (meshes
h = 25 … 12.5 mm) against α/2ω = 1.4e-2 for classical α M; it vanishes under refinement.
The β part reproduces ζ = βω/2 exactly.  Use β for structural damping; mass-proportional
damping of whole-body vibrations needs the body's (not the element's) rigid motion removed,
which is a dense rank-6 correction and does not fit a sparse element C.  Elements with
det F < 0.05 (crushed or inverted) use n_a = R g_a instead of F⁻ᵀ g_a to stay bounded.

Performance: all per-element work is vectorised over elements in a structure-of-arrays
layout (components first, elements last) and done in batches of 4096 elements that stay in
cache.  F = Σ_a x_a ⊗ g_a of all elements is one product with a precomputed sparse operator B
(9E × ndof), the nodal forces are one product with Bᵀ (no scatter loops).  The CSR pattern
(3×3 node blocks; element upper blocks summed by a precomputed 0/1 matrix, then mirrored) is
built once and shared by M, K0, K and C; an assembly only fills the data array, and
``tangent=False`` skips it for residual-only calls.  Measured on a 2-core VM (box meshes,
strain 1e-3 + large rotation): 1.2k DOF / 1.5k tets 0.33 ms forces only (0.55 ms with β
damping, 0.83 ms with α and β), 0.90 ms with K (1.7 ms with K and C); 54k DOF / 96k tets
24 ms forces only, 69 ms with K — linear in the number of tets (≈ 0.2-0.25 µs per tet for the
elastic force).  Memory: B and Bᵀ ≈ 0.9 kB per tet, the reused assembly scratch 80·ncol bytes
per tet (ncol = 9 for K, up to 19 for C): ~0.1 GB at 100k tets.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..assembly import Pattern
from ..kernels import tet_von_mises_kernel
from ..meshes import check_connected
from .base import InternalForces

_NO_GRADIENT = np.zeros((0, 6))

__all__ = ["CorotationalTets"]

# local node pairs (a <= b) of the 10 upper 3x3 blocks of a 12x12 element matrix
_PA = np.array([0, 1, 2, 3, 0, 0, 0, 1, 1, 2])
_PB = np.array([0, 1, 2, 3, 1, 2, 3, 2, 3, 3])
_DIAG = _PA == _PB
_TRANSPOSE = np.array([0, 3, 6, 1, 4, 7, 2, 5, 8])    # row-major 3x3 index of the transpose


_NEWTON_TOL = 4.5e-8     # det X − 1 below this: one more Newton step leaves an error ≤ 1e-15
_NEWTON_MAXIT = 30
_DET_SVD = 1e-6          # det F below this -> SVD path with reflection fix
_DET_SPATIAL = 0.05      # det F below this -> damping uses R g_a instead of F^-T g_a
_CHUNK = 4096            # elements per vectorised batch (keeps the working set in L2 cache)
_BLOCK_CHUNK = 1024      # elements per batch when computing 12x12 element matrices


def _mul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Batched 3x3 product A B in SoA layout: A, B (3, 3, n) -> (3, 3, n)."""
    C = A[:, 0:1] * B[0:1]
    C += A[:, 1:2] * B[1:2]
    C += A[:, 2:3] * B[2:3]
    return C


def _apply_to_gradients(A: np.ndarray, G: np.ndarray) -> np.ndarray:
    """A g_a for the 4 nodes: A (3, 3, n), G (4, 3, n) -> (4, 3, n)."""
    H = A[None, :, 0] * G[:, None, 0]
    H += A[None, :, 1] * G[:, None, 1]
    H += A[None, :, 2] * G[:, None, 2]
    return H


def _inv_sym(J: np.ndarray) -> np.ndarray:
    """Inverse of symmetric 3x3 matrices J (3, 3, n) via the cofactors."""
    c00 = J[1, 1] * J[2, 2] - J[1, 2] * J[1, 2]
    c01 = J[0, 2] * J[1, 2] - J[0, 1] * J[2, 2]
    c02 = J[0, 1] * J[1, 2] - J[0, 2] * J[1, 1]
    c11 = J[0, 0] * J[2, 2] - J[0, 2] * J[0, 2]
    c12 = J[0, 1] * J[0, 2] - J[0, 0] * J[1, 2]
    c22 = J[0, 0] * J[1, 1] - J[0, 1] * J[0, 1]
    inv_det = 1.0 / (J[0, 0] * c00 + J[0, 1] * c01 + J[0, 2] * c02)
    out = np.empty_like(J)
    for (i, j), c in zip([(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)], [c00, c01, c02, c11, c12, c22]):
        np.multiply(c, inv_det, out=out[i, j])
        if i != j:
            out[j, i] = out[i, j]
    return out


def _fill(P: np.ndarray) -> None:
    """Periodic padding of a (5, 5, n) buffer holding a 3x3 matrix in P[:3, :3]."""
    P[3:5, :3] = P[0:2, :3]
    P[:, 3:5] = P[:, 0:2]


def _cofdet(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cofactor matrix (3, 3, n) and determinant (n,) of the padded matrix P (5, 5, n).

    cof_ij = A_{i+1,j+1} A_{i+2,j+2} − A_{i+1,j+2} A_{i+2,j+1} (indices mod 3) = (det A) A⁻ᵀ.
    """
    c = P[1:4, 1:4] * P[2:5, 2:5]
    c -= P[1:4, 2:5] * P[2:5, 1:4]
    d = P[0, 0] * c[0, 0] + P[0, 1] * c[0, 1] + P[0, 2] * c[0, 2]
    return c, d


def _svd_rotation(F: np.ndarray) -> np.ndarray:
    """Proper rotation of the polar decomposition of F (n, 3, 3) via SVD with reflection fix."""
    U, _, Vt = np.linalg.svd(F)
    R = U @ Vt
    neg = np.linalg.det(R) < 0.0
    if neg.any():
        U[neg, :, 2] *= -1.0                     # column of the smallest singular value
        R[neg] = U[neg] @ Vt[neg]
    return R


def _polar(F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation R of the polar decomposition F = R S, batched over elements (SoA layout).

    Parameters
    ----------
    F : (3, 3, n) deformation gradients.

    Returns
    -------
    R : (3, 3, n) proper rotations (world ← co-rotated element frame).
    cofF : (3, 3, n) cofactor matrix of F (F⁻ᵀ = cofF / detF).
    detF : (n,) det F.

    Newton iteration X ← ½(γX + γ⁻¹X⁻ᵀ) from X = F (X⁻ᵀ = cof X / det X), determinant scaling
    γ = |det X|^(-1/3) in the first step only.  Every later iterate has all singular values
    σ ≥ 1, so its error e = max|σ − 1| = ‖X − R‖₂ is bounded by det X − 1 (computed anyway),
    and one more step gives e' = (σ−1)²/(2σ) ≤ e²/2.  Hence: stop without a step when
    det − 1 ≤ 1e-15, or after the step taken at det − 1 ≤ 4.5e-8 (e' ≤ 1e-15).  Elements with
    det F ≤ 1e-6 (inverted / flat) or not converged after 30 steps use :func:`_svd_rotation`.
    """
    n = F.shape[2]
    Ap = np.empty((5, 5, n))
    Bp = np.empty((5, 5, n))
    Ap[:3, :3] = F
    _fill(Ap)
    cofF, detF = _cofdet(Ap)
    bad = detF <= _DET_SVD
    nbad = int(np.count_nonzero(bad))
    det = np.where(bad, 1.0, detF) if nbad else detF
    g = np.cbrt(det)
    X = Bp[:3, :3]
    np.multiply(Ap[:3, :3], 0.5 / g, out=X)
    X += cofF * (0.5 * g / det)
    if nbad:
        X[:, :, bad] = np.eye(3)[:, :, None]                  # parked; replaced by the SVD below
    Ap, Bp = Bp, Ap
    converged = False
    for _ in range(_NEWTON_MAXIT):
        _fill(Ap)
        c, d = _cofdet(Ap)
        err = d.max() - 1.0                                   # ≥ max_e ‖X_e − R_e‖₂
        if err <= 1e-15:
            converged = True
            break
        X = Bp[:3, :3]
        np.multiply(Ap[:3, :3], 0.5, out=X)
        c *= 0.5 / d
        X += c
        Ap, Bp = Bp, Ap
        if err <= _NEWTON_TOL:
            converged = True
            break
    R = Ap[:3, :3]
    if not converged:                                         # stragglers: SVD for those
        _fill(Ap)
        bad = bad | (_cofdet(Ap)[1] - 1.0 > _NEWTON_TOL)
        nbad = 1
    if nbad:
        idx = np.flatnonzero(bad)
        R[:, :, idx] = _svd_rotation(F[:, :, idx].transpose(2, 0, 1)).transpose(1, 2, 0)
    return R, cofF, detF


class CorotationalTets:
    """Co-rotational linear tetrahedra, isotropic linear elastic, 3 DOF per node (world axes).

    Implements :class:`mm_object_fem.elements.base.ElementGroup`; see the module docstring for
    the formulation, robustness and damping model.

    Parameters
    ----------
    nodes0 : (N, 3) float [m]
        Reference (stress-free) node positions, world axes.
    tets : (E, 4) int
        Node indices of each tetrahedron, positively oriented:
        det[X1 − X0, X2 − X0, X3 − X0] > 0.
    young : float [Pa]
        Young's modulus E > 0.
    poisson : float [-]
        Poisson's ratio, −1 < ν < 0.5.
    density : float [kg/m³]
        Mass density ρ > 0.
    damping_mass : {'consistent', 'lumped'}
        Element mass used by the α (mass-proportional) part of the damping.
    require_connected : bool
        Reject meshes whose tets do not connect all nodes (an unused node has no mass).

    Raises
    ------
    ValueError
        With the offending item named: ``"tet 17: inverted (volume -1.2e-06 m³)"``,
        ``"tet 3: degenerate (volume 1.0e-21 m³)"`` (|V| < 1e-12 ℓ³, ℓ the longest edge),
        ``"young: ..."``, ``"poisson: ..."``, ``"density: ..."``,
        ``"tet 5: node index 99 out of range [0, 50)"``, ``"mesh is disconnected: 2 components"``
        (the first bad tet is named; ``" (k more bad tets)"`` is appended when there are more).

    Attributes
    ----------
    dofs_per_node : int (= 3)
    n_nodes, n_elements, ndof, nnz : int  (nnz of the shared K / C / consistent-M pattern)
    nodes0 : (N, 3) [m];  tets : (E, 4) int (as given)
    young, poisson, density, lam, mu : float [Pa, -, kg/m³, Pa, Pa]

    Notes
    -----
    K, C and the consistent M all have the same CSR pattern (3×3 node blocks, sorted indices,
    explicit zeros kept), so sums like M + γhC + βh²K stay cheap.  An instance reuses one
    assembly scratch buffer: do not call it from several threads at once.

    Methods
    -------
    mass_matrix(lumped), stiffness_matrix(), internal_forces(x, v, alpha=, beta=, tangent=),
    strain_energy(x) [J], stress(x) (E, 3, 3) [Pa] world axes, von_mises(x) (E,) [Pa],
    element_volumes() (E,) [m³], inverted(x) (E,) bool.

    Examples
    --------
    >>> from mm_object_fem.meshes import box_tets
    >>> X, T = box_tets((1.0, 0.2, 0.2), (10, 2, 2))
    >>> body = CorotationalTets(X, T, young=2e9, poisson=0.3, density=1100.0)
    >>> out = body.internal_forces(X, None)           # stress-free: zero force (roundoff)
    >>> bool(abs(out.f_elastic).max() < 1e-6)         # [N]
    True
    >>> out.K.shape == (body.ndof, body.ndof)
    True
    >>> body.internal_forces(X, None, tangent=False).K is None
    True
    """

    dofs_per_node = 3

    def __init__(self, nodes0: np.ndarray, tets: np.ndarray, young: float, poisson: float,
                 density: float, damping_mass: str = "consistent", require_connected: bool = True):
        young, poisson, density = float(young), float(poisson), float(density)
        if not np.isfinite(young) or young <= 0.0:
            raise ValueError(f"young: Young's modulus must be > 0 Pa (got {young:g})")
        if not np.isfinite(poisson) or not -1.0 < poisson < 0.5:
            raise ValueError(f"poisson: Poisson's ratio must satisfy -1 < nu < 0.5 (got {poisson:g})")
        if not np.isfinite(density) or density <= 0.0:
            raise ValueError(f"density: must be > 0 kg/m³ (got {density:g})")
        if damping_mass not in ("consistent", "lumped"):
            raise ValueError(f"damping_mass: must be 'consistent' or 'lumped' (got {damping_mass!r})")
        X = np.array(nodes0, dtype=float)
        if X.ndim != 2 or X.shape[1] != 3 or X.shape[0] < 4:
            raise ValueError(f"nodes0: must be an (N, 3) array with N >= 4 (got shape {X.shape})")
        if not np.isfinite(X).all():
            raise ValueError(f"nodes0: node {int(np.flatnonzero(~np.isfinite(X).all(1))[0])} is not finite")
        T = np.asarray(tets)
        if T.ndim != 2 or T.shape[1] != 4 or T.shape[0] == 0:
            raise ValueError(f"tets: must be a non-empty (E, 4) integer array (got shape {T.shape})")
        if not np.issubdtype(T.dtype, np.integer):
            raise ValueError(f"tets: must be an integer array (got dtype {T.dtype})")
        T = T.astype(np.int64)
        N = X.shape[0]
        out = (T < 0) | (T >= N)
        if out.any():
            e, a = np.argwhere(out)[0]
            raise ValueError(f"tet {e}: node index {T[e, a]} out of range [0, {N})")
        if require_connected:
            check_connected(N, T)

        # signed volumes in the given ordering, degeneracy relative to the longest edge
        P = X[T]
        Dm = (P[:, 1:] - P[:, :1]).transpose(0, 2, 1)             # (E, 3, 3) columns = edges
        vol = np.linalg.det(Dm) / 6.0
        edges = P[:, [1, 2, 3, 2, 3, 3]] - P[:, [0, 0, 0, 1, 1, 2]]
        ell = np.sqrt((edges ** 2).sum(-1).max(-1))
        degen = np.abs(vol) < 1e-12 * ell ** 3
        inverted = (vol < 0.0) & ~degen
        bad = np.flatnonzero(degen | inverted)
        if bad.size:
            e = int(bad[0])
            kind = "degenerate" if degen[e] else "inverted"
            more = f" ({bad.size - 1} more bad tets)" if bad.size > 1 else ""
            raise ValueError(f"tet {e}: {kind} (volume {vol[e]:.1e} m³){more}")

        self.nodes0 = X
        self.tets = T
        self.n_nodes = N
        self.n_elements = T.shape[0]
        self.ndof = 3 * N
        self.young, self.poisson, self.density = young, poisson, density
        self.lam = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson))
        self.mu = young / (2.0 * (1.0 + poisson))
        self.damping_mass = damping_mass
        self._volumes = vol.copy()

        # internal node order: ascending per tet (element matrices are order-free); then every
        # local pair a < b maps to a global upper block (p < q)
        Ts = np.sort(T, axis=1)
        Ps = X[Ts]
        Dm = (Ps[:, 1:] - Ps[:, :1]).transpose(0, 2, 1)
        Dinv = np.linalg.inv(Dm)                                  # (E, 3, 3): row k = g_{k+1}
        G = np.empty((self.n_elements, 4, 3))
        G[:, 1:] = Dinv
        G[:, 0] = -Dinv.sum(1)
        self._tT = np.ascontiguousarray(Ts.T)                     # (4, E)
        self._G = np.ascontiguousarray(G.transpose(1, 2, 0))      # (4, 3, E) [a, j, e]
        V = np.abs(vol)
        self._V = V
        self._lamV = self.lam * V
        self._muV = self.mu * V
        self._c_damp = density * V / (20.0 if damping_mass == "consistent" else 4.0)
        self._dof = (3 * self._tT[:, None, :] + np.arange(3)[None, :, None]).astype(np.intp)  # (4,3,E)
        r0 = Ps - Ps.mean(1, keepdims=True)                      # (E, 4, 3) X_a − X̄
        self._Theta0 = np.ascontiguousarray(np.einsum("eai,eaj->ije", r0, r0))  # Σ_a r_a r_aᵀ
        # g_a · g_b of the 10 upper pairs (10, E)
        self._gg = (self._G[_PA] * self._G[_PB]).sum(1)
        self._build_pattern()
        self.pattern = Pattern((3 * T[:, :, None] + np.arange(3)).reshape(-1, 12), self.ndof)
        assert np.array_equal(self.pattern.indices, self._indices) and np.array_equal(self.pattern.indptr, self._indptr)
        self._build_gradient_operator()
        self._K0 = None
        self._M = {}
        self._scratch = np.empty((0, 10, self.n_elements))

    # ------------------------------------------------------------------ sparsity pattern
    def _build_pattern(self) -> None:
        """CSR pattern of 3×3 node blocks; element upper blocks -> unique upper blocks -> CSR."""
        N, E = self.n_nodes, self.n_elements
        p = self._tT[_PA]                                         # (10, E), p <= q
        q = self._tT[_PB]
        key = p.astype(np.int64) * N + q
        ukey, inv = np.unique(key.ravel(), return_inverse=True)
        nub = ukey.size
        bp, bq = ukey // N, ukey % N
        inv = inv.reshape(10, E)
        # 0/1 matrix summing element-block data (column k*E + e, pair k of element e) per upper block
        self._sum = sp.csr_matrix((np.ones(10 * E), (inv.ravel(), np.arange(10 * E))), shape=(nub, 10 * E))
        self._nub = nub
        # Σ_e V (g_a·g_b) per upper block (the μ (g_a·g_b) I part of R Kₑ Rᵀ is rotation-free)
        self._GG0 = self._sum @ (self._V[None, :] * self._gg).ravel()
        # full block list: upper (p, q) and mirrored (q, p) for p < q
        off = bp != bq
        ub = np.arange(nub)
        i3, j3 = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
        i3, j3 = i3.ravel(), j3.ravel()
        rows_u = (3 * bp[:, None] + i3[None]).ravel()
        cols_u = (3 * bq[:, None] + j3[None]).ravel()
        src_u = (9 * ub[:, None] + 3 * i3[None] + j3[None]).ravel()
        uo = ub[off]
        rows_l = (3 * bq[off][:, None] + i3[None]).ravel()
        cols_l = (3 * bp[off][:, None] + j3[None]).ravel()
        src_l = (9 * uo[:, None] + 3 * j3[None] + i3[None]).ravel()   # transposed entry
        rows = np.concatenate([rows_u, rows_l])
        cols = np.concatenate([cols_u, cols_l])
        src = np.concatenate([src_u, src_l])
        order = np.lexsort((cols, rows))
        src = src[order]
        self._perm = (src % 9) * nub + src // 9                   # into the (9, nub) block data
        ndof = self.ndof
        idx_dtype = np.int32 if max(ndof, rows.size) < 2 ** 31 - 1 else np.int64
        self._indices = cols[order].astype(idx_dtype)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=ndof))]).astype(idx_dtype)
        self.nnz = self._perm.size

    def _assemble(self, fill, ncol: int, finish) -> sp.csr_matrix:
        """Assemble a symmetric matrix with the shared CSR pattern from per-element block data.

        ``fill(sl, W)`` writes ``ncol`` numbers per element upper block into W (ncol, 10, n)
        for the elements in slice sl (cache-sized batches, SoA: elements last); the
        pre-built 0/1 summation matrix adds them per global upper block, U (ncol, nub);
        ``finish(U)`` turns that into the 9 entries of each 3×3 upper block (9, nub), which are
        mirrored into CSR order by one gather.  Because λ, μ, ρ are uniform in the group,
        λ Σ_e V h_a h_bᵀ + μ (Σ_e V h_a h_bᵀ)ᵀ is formed after the sum, so an element
        contributes one outer product per block instead of two.
        """
        E = self.n_elements
        if self._scratch.shape[0] < ncol:                        # reused: no page faults per call
            self._scratch = np.empty((ncol, 10, E))
        W = self._scratch[:ncol]
        for s0 in range(0, E, _BLOCK_CHUNK):
            sl = slice(s0, min(s0 + _BLOCK_CHUNK, E))
            fill(sl, W[:, :, sl])
        U = np.empty((ncol, self._nub))
        for c in range(ncol):
            U[c] = self._sum @ W[c].ravel()
        data = np.ascontiguousarray(finish(U)).ravel()[self._perm]
        return self._csr(data)

    def _csr(self, data: np.ndarray) -> sp.csr_matrix:
        """CSR matrix with the cached pattern (own copies of the index arrays, so in-place
        operations such as ``eliminate_zeros`` on one result cannot corrupt the others)."""
        A = sp.csr_matrix((data, self._indices.copy(), self._indptr.copy()), shape=(self.ndof, self.ndof),
                          copy=False)
        A.has_sorted_indices = True
        return A

    def _finish_elastic(self, U9: np.ndarray, diag: np.ndarray | None, scale: float = 1.0) -> np.ndarray:
        """scale · (λ U + μ Uᵀ + μ diag I) per upper block; U9 (9, nub) row-major 3×3, diag (nub,)."""
        B = (scale * self.lam) * U9
        B += (scale * self.mu) * U9[_TRANSPOSE]
        if diag is not None:
            B[[0, 4, 8]] += (scale * self.mu) * diag
        return B

    @staticmethod
    def _outer_into(W9: np.ndarray, A: np.ndarray, B: np.ndarray, accumulate: bool = False) -> None:
        """W9 (9, 10, n) (=|+=) A_i B_j of the 10 pairs; A, B (10, 3, n)."""
        out = np.reshape(W9, (3, 3) + W9.shape[1:], copy=False)
        At = A.transpose(1, 0, 2)[:, None]
        Bt = B.transpose(1, 0, 2)[None]
        if accumulate:
            out += At * Bt
        else:
            np.multiply(At, Bt, out=out)

    def _fill_stiffness(self, H: np.ndarray, sl: slice, W: np.ndarray) -> None:
        """V h_a h_bᵀ of the 10 upper pairs into W[0:9]; H (4, 3, n) = R g_a."""
        self._outer_into(W[0:9], (H * self._V[sl])[_PA], H[_PB])

    def _fill_damping(self, Nsp: np.ndarray, Rn: np.ndarray | None, S: np.ndarray | None, sl: slice,
                      W: np.ndarray, alpha: float, beta: float) -> None:
        """Per-element data of C for the 10 upper pairs (see :meth:`_damping_matrix`).

        Rows 0-8: V n_a n_bᵀ (β part, if β ≠ 0); next 9 (if α ≠ 0): αc times
        r_b u_aᵀ − (S r_b) r_aᵀ + (r_a·r_b) S with S = J⁻¹, u_a = tr(S) r_a − S r_a; last: the
        coefficient of I, β μ V (n_a·n_b) + αc[(δ_ab − ¼) + (S r_a)·r_b − (r_a·r_b) tr S].
        (The α rows are αc Q_ab = αc[(δ_ab − ¼) I + [r_a]× J⁻¹ [r_b]×], written out.)
        """
        diag = W[-1]
        diag.fill(0.0)
        c0 = 0
        if beta != 0.0:
            Na, Nb = Nsp[_PA], Nsp[_PB]
            V = self._V[sl]
            self._outer_into(W[0:9], Na * V, Nb)
            diag += (beta * self.mu) * V * (Na * Nb).sum(1)
            c0 = 9
        if alpha != 0.0:
            ac = alpha * self._c_damp[sl]
            SR = S[None, :, 0] * Rn[:, None, 0]
            SR += S[None, :, 1] * Rn[:, None, 1]
            SR += S[None, :, 2] * Rn[:, None, 2]                  # (4, 3, n) S r_a
            trS = S[0, 0] + S[1, 1] + S[2, 2]
            Ra, Rb = Rn[_PA], Rn[_PB]
            rr = (Ra * Rb).sum(1)                                 # (10, n)
            U = (Rn * trS - SR) * ac                              # αc u_a
            Q = W[c0:c0 + 9]
            self._outer_into(Q, Rb, U[_PA])
            self._outer_into(Q, -SR[_PB] * ac, Ra, accumulate=True)
            Q += (rr * ac)[None] * S.reshape(9, 1, -1)
            diag += ac * (np.where(_DIAG, 0.75, -0.25)[:, None] + (SR[_PA] * Rb).sum(1) - rr * trS)

    def _damping_matrix(self, FinvT_all, A_all, Theta_all, alpha: float, beta: float) -> sp.csr_matrix:
        """C = β Σ_e V Ñᵀ D Ñ + α Σ_e c Q: blocks β[λ X + μ Xᵀ] + αc Q_ab with X = Σ V n_a n_bᵀ."""
        G = self._G

        def fill(sl, W):
            Gs = G[:, :, sl]
            Nsp = _apply_to_gradients(FinvT_all[:, :, sl], Gs) if beta != 0.0 else None
            if alpha != 0.0:
                Rn = _apply_to_gradients(A_all[:, :, sl], Gs)    # r_a = F Θ0 g_a
                Th = Theta_all[:, :, sl]
                J = -Th
                trT = Th[0, 0] + Th[1, 1] + Th[2, 2]
                for i in range(3):
                    J[i, i] += trT
                S = _inv_sym(J)                                   # J⁻¹, J = tr(Θ) I − Θ
            else:
                Rn = S = None
            self._fill_damping(Nsp, Rn, S, sl, W, alpha, beta)

        def finish(U):
            c0 = 0
            B = np.zeros((9, U.shape[1]))
            if beta != 0.0:
                B += self._finish_elastic(U[0:9], None, beta)
                c0 = 9
            if alpha != 0.0:
                B += U[c0:c0 + 9]
            B[[0, 4, 8]] += U[-1]
            return B

        ncol = 1 + (9 if beta != 0.0 else 0) + (9 if alpha != 0.0 else 0)
        return self._assemble(fill, ncol, finish)

    # ------------------------------------------------------------------ protocol
    def element_volumes(self) -> np.ndarray:
        """(E,) reference volumes [m³] (positive for valid input)."""
        return self._volumes.copy()

    def mass_matrix(self, lumped: bool = False) -> sp.csr_matrix:
        """Mass matrix (ndof, ndof) [kg] of the nodal translations.

        Consistent: Mₑ = ρ∫NᵀN dV = ρV/20 (1 + δ_ab) I₃ (exact for linear N; it integrates
        the kinetic energy of any linear velocity field exactly, e.g. a rigid spin).  Lumped:
        row sums, ρV/4 per node and direction (diagonal).  Both total ρV per direction and are
        constant (reference configuration), hence exactly invariant under rigid motion.
        """
        key = bool(lumped)
        if key not in self._M:
            m = self.density * self._V
            if lumped:
                d = np.bincount(self._tT.ravel(), weights=np.tile(0.25 * m, 4), minlength=self.n_nodes)
                self._M[key] = sp.diags(np.repeat(d, 3), format="csr")
            else:
                w = np.where(_DIAG, 2.0, 1.0)[:, None] / 20.0

                def fill(sl, W):
                    W[0] = w * m[sl]

                def finish(U):
                    B = np.zeros((9, U.shape[1]))
                    B[[0, 4, 8]] = U[0]
                    return B
                self._M[key] = self._assemble(fill, 1, finish)
        return self._M[key].copy()

    def stiffness_matrix(self) -> sp.csr_matrix:
        """Linear stiffness K0 (ndof, ndof) [N/m] = Σ ∫BᵀDB dV in the reference configuration."""
        if self._K0 is None:
            self._K0 = self._assemble(lambda sl, W: self._fill_stiffness(self._G[:, :, sl], sl, W), 9,
                                      lambda U: self._finish_elastic(U, self._GG0))
        return self._K0.copy()

    # ------------------------------------------------------------------ per-chunk kernels
    def _build_gradient_operator(self) -> None:
        """Sparse B (9E × ndof): x ↦ F = Σ_a x_a ⊗ g_a of every element, and Bᵀ: P ↦ f_a = P g_a.

        Rows are laid out chunk by chunk, component-major inside a chunk: the F of chunk
        [s, s+n) is the contiguous slice [9s, 9(s+n)) and reshapes to (3, 3, n) without copy.
        """
        E = self.n_elements
        e = np.arange(E)
        s = (e // _CHUNK) * _CHUNK
        n = np.minimum(_CHUNK, E - s)
        rows, cols, vals = [], [], []
        for i in range(3):
            for j in range(3):
                r = 9 * s + (3 * i + j) * n + (e - s)
                for a in range(4):
                    rows.append(r)
                    cols.append(self._dof[a, i])
                    vals.append(self._G[a, j])
        B = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(9 * E, self.ndof))
        self._B = B
        self._BT = B.T.tocsr()

    def _check_positions(self, x: np.ndarray, name: str = "x") -> np.ndarray:
        """Validate (N, 3) and return it flattened, shifted by its mean.

        The shift changes no gradient (Σ_a g_a = 0) but keeps F = Σ_a x_a ⊗ g_a free of the
        cancellation error of a large common offset (an object 10 m or 100 m from the origin,
        a fast common drift velocity).
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_nodes, 3):
            raise ValueError(f"{name}: must have shape ({self.n_nodes}, 3) (got {x.shape})")
        c = x.mean(axis=0)
        if not np.isfinite(c).all() or not np.isfinite(x).all():
            bad = int(np.flatnonzero(~np.isfinite(x).all(axis=1))[0])
            raise ValueError(f"{name}: node {bad} is not finite ({x[bad]})")
        return (x - c).ravel()

    def _chunks(self):
        E = self.n_elements
        for s in range(0, E, _CHUNK):
            yield slice(s, min(s + _CHUNK, E))

    @staticmethod
    def _view(flat: np.ndarray, sl: slice) -> np.ndarray:
        """(3, 3, n) view of the chunk sl of a chunk-blocked (9E,) array."""
        return flat[9 * sl.start:9 * sl.stop].reshape(3, 3, sl.stop - sl.start)

    def _sigma_V(self, F: np.ndarray, R: np.ndarray, sl: slice) -> np.ndarray:
        """V σ_local (3, 3, n) [N m]: σ = λ tr(ε) I + 2με with ε = sym(RᵀF) − I."""
        S = R[0][:, None] * F[0][None]                            # S_ij = Σ_k R_ki F_kj
        S += R[1][:, None] * F[1][None]
        S += R[2][:, None] * F[2][None]
        sig = S + S.transpose(1, 0, 2)
        muV = self._muV[sl]
        sig *= muV
        coef = self._lamV[sl] * (S[0, 0] + S[1, 1] + S[2, 2] - 3.0) - 2.0 * muV
        for i in range(3):
            sig[i, i] += coef
        return sig

    def _piola_V(self, F: np.ndarray, R: np.ndarray, sl: slice, out: np.ndarray) -> None:
        """V R σ_local (3, 3, n) [N m] into out, without forming S: since S = RᵀF is symmetric,
        R sym(S) = F and V R σ = 2μV F + (λV(tr S − 3) − 2μV) R, with tr S = Σ_ij R_ij F_ij."""
        trS = (R * F).sum(axis=(0, 1))
        muV = self._muV[sl]
        coef = self._lamV[sl] * (trS - 3.0) - 2.0 * muV
        np.multiply(F, 2.0 * muV, out=out)
        out += R * coef

    # ------------------------------------------------------------------ forces
    def internal_forces(self, x: np.ndarray, v: np.ndarray | None, R: np.ndarray | None = None,
                        omega: np.ndarray | None = None, alpha: float = 0.0,
                        beta: float = 0.0, tangent: bool = True) -> InternalForces:
        """Co-rotational elastic force and deformation-rate Rayleigh damping.

        Parameters
        ----------
        x : (N, 3) [m]  current node positions, world axes
        v : (N, 3) [m/s]  node velocities, world axes (None = at rest)
        R, omega : ignored (3-DOF nodes carry no orientation)
        alpha : [1/s]  mass-proportional coefficient (acts on each element's deformation
            velocity, see the module docstring for what that means for global modes)
        beta : [s]  stiffness-proportional coefficient (on the rate of deformation)
        tangent : when False only the forces are computed and K = C = None (residual-only calls
            cost about a third of a full call, see the module docstring)

        Returns
        -------
        InternalForces
            f_elastic (ndof,) [N]: restoring force, M a + f_elastic + f_damping = f_ext; it is
            exactly ∂(strain_energy)/∂x.  f_damping (ndof,) [N].  K (ndof, ndof) csr [N/m]:
            Σ R Kₑ Rᵀ, symmetric (the geometric term of ∂R/∂x is omitted, relative size |ε|).
            C (ndof, ndof) csr [N s/m]: ∂f_damping/∂v, exact (f_damping = C v), symmetric PSD.
        """
        alpha, beta = float(alpha), float(beta)
        xflat = self._check_positions(x)
        damp = v is not None and (alpha != 0.0 or beta != 0.0)
        E = self.n_elements
        F_all = self._B @ xflat                                   # (9E,) chunk-blocked F
        P_all = np.empty(9 * E)
        R_all = np.empty((3, 3, E)) if tangent else None
        if damp:
            Fd_all = self._B @ self._check_positions(v, "v")      # Ḟ
            Pd_all = np.empty(9 * E)
            FinvT_all = np.empty((3, 3, E)) if beta != 0.0 else None
            if alpha != 0.0:
                A_all = np.empty((3, 3, E))
                Theta_all = np.empty((3, 3, E))
            else:
                A_all = Theta_all = None
        for sl in self._chunks():
            F = self._view(F_all, sl)
            Rm, cofF, detF = _polar(F)
            if tangent:
                R_all[:, :, sl] = Rm
            self._piola_V(F, Rm, sl, self._view(P_all, sl))
            if damp:
                Fd = self._view(Fd_all, sl)
                Pd = self._view(Pd_all, sl)
                if beta != 0.0:                                   # β: f_a = τ n_a = (τ F⁻ᵀ) g_a
                    ok = detF >= _DET_SPATIAL
                    if ok.all():
                        FinvT = cofF / detF
                    else:
                        FinvT = np.where(ok, cofF / np.where(ok, detF, 1.0), Rm)
                    FinvT_all[:, :, sl] = FinvT
                    L = Fd[:, 0][:, None] * FinvT[:, 0][None]     # L = Ḟ F⁻¹
                    L += Fd[:, 1][:, None] * FinvT[:, 1][None]
                    L += Fd[:, 2][:, None] * FinvT[:, 2][None]
                    d = L + L.transpose(1, 0, 2)
                    d *= 0.5                                      # deformation rate sym(L)
                    tau = d * ((2.0 * beta) * self._muV[sl])
                    trd = (beta * self._lamV[sl]) * (d[0, 0] + d[1, 1] + d[2, 2])
                    for i in range(3):
                        tau[i, i] += trd
                    np.multiply(tau[:, 0:1], FinvT[0:1], out=Pd)
                    Pd += tau[:, 1:2] * FinvT[1:2]
                    Pd += tau[:, 2:3] * FinvT[2:3]
                else:
                    Pd.fill(0.0)
                if alpha != 0.0:
                    # α: f_a = αc (v_a − v̄ − ω × r_a), ω the least-squares element spin
                    Th0 = self._Theta0[:, :, sl]
                    A = _mul(F, Th0)                              # r_a = F Θ0 g_a
                    Bv = _mul(Fd, Th0)                            # v_a − v̄ = Ḟ Θ0 g_a
                    Ft = F.transpose(1, 0, 2)
                    Th = _mul(A, Ft)                              # Θ = Σ r_a r_aᵀ
                    LT = _mul(Bv, Ft)                             # Σ (v_a − v̄) r_aᵀ
                    m0 = LT[2, 1] - LT[1, 2]                      # m = Σ_a r_a × (v_a − v̄)
                    m1 = LT[0, 2] - LT[2, 0]
                    m2 = LT[1, 0] - LT[0, 1]
                    trT = Th[0, 0] + Th[1, 1] + Th[2, 2]
                    J00, J11, J22 = trT - Th[0, 0], trT - Th[1, 1], trT - Th[2, 2]   # J = tr(Θ) I − Θ
                    J01, J02, J12 = -Th[0, 1], -Th[0, 2], -Th[1, 2]
                    c00, c11, c22 = J11 * J22 - J12 * J12, J00 * J22 - J02 * J02, J00 * J11 - J01 * J01
                    c01, c02, c12 = J02 * J12 - J01 * J22, J01 * J12 - J02 * J11, J01 * J02 - J00 * J12
                    inv_det = 1.0 / (J00 * c00 + J01 * c01 + J02 * c02)
                    w = np.empty((3, sl.stop - sl.start))                 # ω = J⁻¹ m (best-fit spin)
                    np.multiply(c00 * m0 + c01 * m1 + c02 * m2, inv_det, out=w[0])
                    np.multiply(c01 * m0 + c11 * m1 + c12 * m2, inv_det, out=w[1])
                    np.multiply(c02 * m0 + c12 * m1 + c22 * m2, inv_det, out=w[2])
                    Theta_all[:, :, sl] = Th
                    A_all[:, :, sl] = A
                    Bv[0] -= w[1] * A[2] - w[2] * A[1]            # Bv − [ω]× A
                    Bv[1] -= w[2] * A[0] - w[0] * A[2]
                    Bv[2] -= w[0] * A[1] - w[1] * A[0]
                    Bv *= alpha * self._c_damp[sl]
                    Pd += Bv
        f_el = self._BT @ P_all
        f_d = self._BT @ Pd_all if damp else np.zeros(self.ndof)

        if not tangent:
            return InternalForces(f_el, f_d, None, None)
        G = self._G
        K = self._assemble(
            lambda sl, W: self._fill_stiffness(_apply_to_gradients(R_all[:, :, sl], G[:, :, sl]), sl, W), 9,
            lambda U: self._finish_elastic(U, self._GG0))
        if damp:
            C = self._damping_matrix(FinvT_all, A_all, Theta_all, alpha, beta)
        else:
            C = self._csr(np.zeros(self.nnz))
        return InternalForces(f_el, f_d, K, C)

    def forces_into(self, x, R, v, omega, alpha, beta, tangent, f_el, f_d, K_data, C_data):
        fi = self.internal_forces(x, v, alpha=alpha, beta=beta, tangent=tangent)
        f_el[:] = fi.f_elastic
        f_d[:] = fi.f_damping
        if tangent:
            K_data[:] = fi.K.data
            C_data[:] = fi.C.data

    # ------------------------------------------------------------------ stress
    def _local_stresses(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """σ_local (3, 3, E) [Pa] and R (3, 3, E) at positions x."""
        xflat = self._check_positions(x)
        E = self.n_elements
        sig = np.empty((3, 3, E))
        R_all = np.empty((3, 3, E))
        F_all = self._B @ xflat
        for sl in self._chunks():
            F = self._view(F_all, sl)
            Rm, _, _ = _polar(F)
            R_all[:, :, sl] = Rm
            sig[:, :, sl] = self._sigma_V(F, Rm, sl) / self._V[sl]
        return sig, R_all

    def strain_energy(self, x: np.ndarray, R: np.ndarray | None = None) -> float:
        """Elastic strain energy [J] W = Σ_e V (μ ε:ε + ½ λ tr(ε)²) of the co-rotated strain.

        ε = sym(RᵀF) − I = S − I (polar stretch), so W is invariant under rigid motion, and
        f_elastic = ∂W/∂x exactly (with the polar R, dW = V σ : d(RᵀF) because σ S is symmetric).
        R is ignored (3-DOF nodes).
        """
        xflat = self._check_positions(x)
        F_all = self._B @ xflat
        W = 0.0
        for sl in self._chunks():
            F = self._view(F_all, sl)
            Rm, _, _ = _polar(F)
            S = Rm[0][:, None] * F[0][None]
            S += Rm[1][:, None] * F[1][None]
            S += Rm[2][:, None] * F[2][None]
            eps = 0.5 * (S + S.transpose(1, 0, 2))
            for i in range(3):
                eps[i, i] -= 1.0
            tr = eps[0, 0] + eps[1, 1] + eps[2, 2]
            W += float(self._muV[sl] @ (eps * eps).sum(axis=(0, 1)) + 0.5 * (self._lamV[sl] @ (tr * tr)))
        return W

    def stress(self, x: np.ndarray) -> np.ndarray:
        """(E, 3, 3) small-strain Cauchy-like stress [Pa] in world axes, R σ_local Rᵀ.

        σ_local = λ tr(ε) I + 2με of the co-rotated strain ε = sym(RᵀF) − I, constant per tet.
        """
        sig, Rm = self._local_stresses(x)
        return np.ascontiguousarray(_mul(_mul(Rm, sig), Rm.transpose(1, 0, 2)).transpose(2, 0, 1))

    def von_mises(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(E,) von Mises stress [Pa] of the co-rotated small-strain stress (constant per tet; R ignored)."""
        return self.von_mises_of(self.stress_measures(x))

    def stress_measures(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(E, 6) co-rotated (element-frame) stress [σ_xx, σ_yy, σ_zz, σ_xy, σ_yz, σ_xz] [Pa]: linear in the
        co-rotated strain and invariant under rigid motion (R ignored)."""
        s, _ = self._local_stresses(x)
        return np.stack([s[0, 0], s[1, 1], s[2, 2], s[0, 1], s[1, 2], s[0, 2]], axis=-1)

    def von_mises_of(self, measures: np.ndarray) -> np.ndarray:
        """(…,) von Mises stress [Pa] from stress measures (…, 6) (see stress_measures;
        ``kernels.tet_von_mises_kernel``)."""
        m = np.asarray(measures, dtype=float)
        return tet_von_mises_kernel(np.ascontiguousarray(m.reshape(-1, 6)), _NO_GRADIENT).reshape(m.shape[:-1])

    def von_mises_gradient(self, measures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(vm (E,), ∂vm/∂measures (E, 6)) in closed form: ∂vm/∂σ_xx = (2σ_xx − σ_yy − σ_zz)/(2 vm) (and
        cyclically), ∂vm/∂τ = 3τ/vm (zero gradient where vm = 0; ``kernels.tet_von_mises_kernel``)."""
        m = np.ascontiguousarray(np.asarray(measures, dtype=float).reshape(-1, 6))
        grad = np.empty_like(m)
        return tet_von_mises_kernel(m, grad), grad

    def inverted(self, x: np.ndarray) -> np.ndarray:
        """(E,) bool: elements with det F <= 0 at positions x (handled, but worth reporting)."""
        out = np.empty(self.n_elements, dtype=bool)
        F_all = self._B @ self._check_positions(x)
        for sl in self._chunks():
            D = self._view(F_all, sl)
            det = (D[0, 0] * (D[1, 1] * D[2, 2] - D[1, 2] * D[2, 1])
                   - D[0, 1] * (D[1, 0] * D[2, 2] - D[1, 2] * D[2, 0])
                   + D[0, 2] * (D[1, 0] * D[2, 1] - D[1, 1] * D[2, 0]))
            out[sl] = det <= 0.0
        return out
