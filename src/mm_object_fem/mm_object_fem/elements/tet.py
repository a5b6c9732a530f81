"""Co-rotational linear tetrahedra (seed 001 §3: Mᵉ = ∫ρNᵀN dV, Kᵉ = ∫BᵀEB dV, Cᵉ = ∫μNᵀN dV).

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

Robustness: R is computed with a vectorised, determinant-scaled Newton iteration
R ← ½(γR + γ⁻¹R⁻ᵀ) (Higham 1986), which converges quadratically to the orthogonal polar
factor of F (3 iterations at strains ≲ 10⁻³, stopping when the update is < 3·10⁻⁸, i.e. the
remaining error is ~10⁻¹⁵).  Elements with det F ≤ 10⁻⁶ (inverted, flat, or nearly so) and
any element that has not converged after 30 iterations use a batched SVD F = U Σ Vᵀ instead,
with the reflection fix of Irving et al. (2004): if det(U Vᵀ) < 0 the column of U belonging
to the smallest singular value is negated, so R is always a proper rotation and S = Rᵀ F gets
a negative principal stretch; the resulting strain ε = S − I is strongly compressive along
that direction and the elastic force pushes the element back through the flat state instead
of letting it settle as a mirror image.

Tangent: K = R Kₑ Rᵀ (per element; blocks V[λ h_a h_bᵀ + μ h_b h_aᵀ + μ (g_a·g_b) I] with
h_a = R g_a).  The geometric term from the variation of R, (∂R/∂x) Kₑ u, is omitted: it is
of relative size |ε| (zero in the reference and in any rigidly moved state), so the tangent
is exact to O(ε) and symmetric.

Damping (deformation rate only): for element velocities v_a the velocity field is linear,
v(x) = v̄ + L (x − x̄) with L = Ḟ F⁻¹ = Σ_a v_a ⊗ n_a, n_a = F⁻ᵀ g_a (spatial gradients).  Its
rigid-body part is the element translation v̄ plus the spin ω_e × (x − x̄) with
ω_e = axial(skew L) = ½ curl v (the spin of the velocity gradient; for a rigid field it is
exactly the angular velocity, and at zero strain it equals the rate Rᵀ Ṙ of the polar
rotation).  What remains is the deformation rate d = sym(L), and the nodal deformation
velocities v_a − v̄ − ω_e × r_a = d r_a (r_a = x_a − x̄).  Rayleigh damping acts on that only:

* β Kₑ in the co-rotated frame: stress βD:d, i.e. Kₑ applied to the deformation rate (the
  spatial gradients n_a = R S⁻¹ g_a are R g_a up to O(ε));
* α Mₑ: dissipation ½ α (d r)ᵀ Mₑ (d r) = ½ α c Σ_a |d r_a|², with c = ρV/20 for the
  consistent element mass (Mₑ = c(I + 11ᵀ)⊗I₃ acts as c·I on velocities with zero sum) or
  c = ρV/4 for the lumped one (``damping_mass``); its variation gives the symmetric stress
  α c sym(d Θ) / V with Θ = Σ_a r_a r_aᵀ.

Both parts are a symmetric "viscous stress" τ, and the nodal damping force is
f_a = V τ n_a, so C = ∂f/∂v = V Ñᵀ 𝔻 Ñ is symmetric positive semi-definite (dissipative),
vanishes exactly on every rigid velocity field of the current configuration (uniform
drift, rigid spin of any speed about any axis), and the damping force has zero resultant
and zero moment (momentum-conserving).  Note that the α part, being restricted to each
element's own deformation rate, is not classical mass-proportional damping of the global
modes: its modal damping scales like (h/λ_mode)² and vanishes under mesh refinement; use β
(stiffness-proportional, mesh-independent) for physical structural damping.  Elements with
det F < 0.05 (crushed or inverted) use n_a = R g_a instead of F⁻ᵀ g_a to stay bounded.

Performance: all per-element work is vectorised over elements in a structure-of-arrays
layout (components first, elements last); the sparse pattern (CSR, 3×3 node blocks, upper
blocks summed once and mirrored) is built once and shared by M, K0, K and C; a call only
fills the data array.  ``internal_forces`` computes the forces eagerly and the tangents K and
C lazily on first access (see :class:`LazyInternalForces`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..meshes import check_connected
from .base import InternalForces

__all__ = ["CorotationalTets", "LazyInternalForces"]

# local node pairs (a <= b) of the 10 upper 3x3 blocks of a 12x12 element matrix
_PA = np.array([0, 1, 2, 3, 0, 0, 0, 1, 1, 2])
_PB = np.array([0, 1, 2, 3, 1, 2, 3, 2, 3, 3])
_DIAG = _PA == _PB


_NEWTON_TOL = 4.5e-8     # det X − 1 below this: one more Newton step leaves an error ≤ 1e-15
_NEWTON_LAST = 1e-4      # det X − 1 below this: two more steps leave an error ≤ 1e-17
_NEWTON_MAXIT = 30
_DET_SVD = 1e-6          # det F below this -> SVD path with reflection fix
_DET_SPATIAL = 0.05      # det F below this -> damping uses R g_a instead of F^-T g_a
_CHUNK = 4096            # elements per vectorised batch (keeps the working set in L2 cache)


def _mul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Batched 3x3 product A B in SoA layout: A, B (3, 3, n) -> (3, 3, n)."""
    C = A[:, 0:1] * B[0:1]
    C += A[:, 1:2] * B[1:2]
    C += A[:, 2:3] * B[2:3]
    return C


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
    and one more step gives e' = (σ−1)²/(2σ) ≤ e²/2.  Hence: stop after the step taken at
    det − 1 ≤ 4.5e-8 (e' ≤ 1e-15), or after one extra step if det − 1 ≤ 1e-4.  Elements with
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
    last = False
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
        if last or err <= _NEWTON_TOL:
            converged = True
            break
        last = err <= _NEWTON_LAST
    R = Ap[:3, :3]
    if not converged:                                         # stragglers: SVD for those
        bad = bad | (_cofdet(Ap)[1] - 1.0 > _NEWTON_TOL)
        nbad = 1
    if nbad:
        idx = np.flatnonzero(bad)
        R[:, :, idx] = _svd_rotation(F[:, :, idx].transpose(2, 0, 1)).transpose(1, 2, 0)
    return R, cofF, detF


class LazyInternalForces(InternalForces):
    """:class:`InternalForces` whose tangents K and C are assembled on first access.

    The forces are computed eagerly by :meth:`CorotationalTets.internal_forces`; the sparse
    K and C (which cost several times more than the forces) are built from the per-element
    quantities of that same call the first time ``.K`` / ``.C`` is read, then cached.  An
    explicit integrator that never reads them never pays for them.  Behaves like the
    dataclass otherwise (fields, ``==``, ``repr``, ``dataclasses.replace``).
    """

    def __init__(self, f_elastic, f_damping, K=None, C=None, *, build_K=None, build_C=None):
        self.f_elastic = f_elastic
        self.f_damping = f_damping
        if (K is None and build_K is None) or (C is None and build_C is None):
            raise ValueError("LazyInternalForces: give K and C or their builders")
        self._K, self._C = K, C
        self._build_K, self._build_C = build_K, build_C

    @property
    def K(self) -> sp.csr_matrix:
        if self._K is None:
            self._K = self._build_K()
            self._build_K = None
        return self._K

    @K.setter
    def K(self, value):
        self._K, self._build_K = value, None

    @property
    def C(self) -> sp.csr_matrix:
        if self._C is None:
            self._C = self._build_C()
            self._build_C = None
        return self._C

    @C.setter
    def C(self, value):
        self._C, self._build_C = value, None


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
        ``"tet 5: node index 99 out of range [0, 50)"``, ``"mesh is disconnected: 2 components"``.

    Attributes
    ----------
    dofs_per_node : int (= 3)
    n_nodes, n_elements, ndof : int
    nodes0 : (N, 3) [m];  tets : (E, 4) int (as given)
    lam, mu : float [Pa]  Lamé constants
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
        self._orient = np.sign(np.linalg.det(Dm))                 # orientation of the sorted order
        Dinv = np.linalg.inv(Dm)                                  # (E, 3, 3): row k = g_{k+1}
        G = np.empty((self.n_elements, 4, 3))
        G[:, 1:] = Dinv
        G[:, 0] = -Dinv.sum(1)
        self._tT = np.ascontiguousarray(Ts.T)                     # (4, E)
        self._Dinv = np.ascontiguousarray(Dinv.transpose(1, 2, 0))  # (3, 3, E) [k, j, e]
        self._G = np.ascontiguousarray(G.transpose(1, 2, 0))      # (4, 3, E) [a, j, e]
        V = np.abs(vol)
        self._V = V
        self._lamV = self.lam * V
        self._muV = self.mu * V
        self._c_damp = density * V / (20.0 if damping_mass == "consistent" else 4.0)
        self._dof = (3 * self._tT[:, None, :] + np.arange(3)[None, :, None]).astype(np.intp)  # (4,3,E)
        self._dof_flat = self._dof.ravel()
        # g_a · g_b of the 10 upper pairs (10, E)
        self._gg = (self._G[_PA] * self._G[_PB]).sum(1)
        self._build_pattern()
        self._K0 = None
        self._M = {}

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
        # target of element-block entry (k, i, j, e) in the flat upper-block data (nub*9)
        ij = (3 * np.arange(3)[:, None] + np.arange(3)[None, :])   # (3, 3)
        self._tgt = (9 * inv[:, None, None, :] + ij[None, :, :, None]).ravel()
        self._nub = nub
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
        self._perm = src[order]
        ndof = self.ndof
        idx_dtype = np.int32 if max(ndof, rows.size) < 2 ** 31 - 1 else np.int64
        self._indices = cols[order].astype(idx_dtype)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=ndof))]).astype(idx_dtype)
        self.nnz = self._perm.size

    def _assemble(self, blocks: np.ndarray) -> sp.csr_matrix:
        """Sum element upper blocks (10, 3, 3, E) into a symmetric CSR matrix (shared pattern)."""
        U = np.bincount(self._tgt, weights=blocks.ravel(), minlength=9 * self._nub)
        data = U[self._perm]
        A = sp.csr_matrix((data, self._indices, self._indptr), shape=(self.ndof, self.ndof), copy=False)
        A.has_sorted_indices = True
        A.has_canonical_format = True
        return A

    # ------------------------------------------------------------------ element blocks
    def _stiffness_blocks(self, H: np.ndarray, scale: float = 1.0, gg: np.ndarray | None = None) -> np.ndarray:
        """Upper blocks (10, 3, 3, E) of scale · V[λ h_a h_bᵀ + μ h_b h_aᵀ + μ (h_a·h_b) I].

        H (4, 3, E): rotated gradients h_a = R g_a (stiffness R Kₑ Rᵀ) or spatial gradients
        n_a (β part of the damping).  ``gg`` = h_a·h_b of the 10 pairs if already known.
        """
        lamV, muV = scale * self._lamV, scale * self._muV
        Ha, Hb = H[_PA], H[_PB]                                   # (10, 3, E)
        blk = (Ha * lamV)[:, :, None, :] * Hb[:, None, :, :]
        blk += (Hb * muV)[:, :, None, :] * Ha[:, None, :, :]
        if gg is None:
            gg = (Ha * Hb).sum(1)
        d = muV * gg                                              # (10, E)
        for i in range(3):
            blk[:, i, i] += d
        return blk

    def _alpha_blocks(self, Nsp: np.ndarray, Theta: np.ndarray, alpha: float) -> np.ndarray:
        """Upper blocks of the α part of C: (αc/4)[(n_a·m_b) I + n_b m_aᵀ + m_b n_aᵀ + (n_a·n_b) Θ].

        From the dissipation ½ α c Σ_c |d r_c|², m_a = Θ n_a.
        """
        ac = 0.25 * alpha * self._c_damp
        M = Theta[None, :, 0] * Nsp[:, None, 0]
        M += Theta[None, :, 1] * Nsp[:, None, 1]
        M += Theta[None, :, 2] * Nsp[:, None, 2]                  # (4, 3, E) m_a = Θ n_a
        Na, Nb, Ma, Mb = Nsp[_PA], Nsp[_PB], M[_PA], M[_PB]
        nn = (Na * Nb).sum(1)
        nm = (Na * Mb).sum(1)
        blk = (Nb * ac)[:, :, None, :] * Ma[:, None, :, :]
        blk += (Mb * ac)[:, :, None, :] * Na[:, None, :, :]
        blk += (ac * nn)[:, None, None, :] * Theta[None]
        for i in range(3):
            blk[:, i, i] += ac * nm
        return blk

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
                blk = np.zeros((10, 3, 3, self.n_elements))
                for i in range(3):
                    blk[:, i, i] = (m / 20.0) * np.where(_DIAG, 2.0, 1.0)[:, None]
                self._M[key] = self._assemble(blk)
        return self._M[key].copy()

    def stiffness_matrix(self) -> sp.csr_matrix:
        """Linear stiffness K0 (ndof, ndof) [N/m] = Σ ∫BᵀDB dV in the reference configuration."""
        if self._K0 is None:
            self._K0 = self._assemble(self._stiffness_blocks(self._G, gg=self._gg))
        return self._K0.copy()

    # ------------------------------------------------------------------ per-chunk kernels
    def _check_positions(self, x: np.ndarray, name: str = "x") -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_nodes, 3):
            raise ValueError(f"{name}: must have shape ({self.n_nodes}, 3) (got {x.shape})")
        return np.ascontiguousarray(x).ravel()

    def _chunks(self):
        E = self.n_elements
        for s in range(0, E, _CHUNK):
            yield slice(s, min(s + _CHUNK, E))

    def _gradient(self, xflat: np.ndarray, sl: slice) -> tuple[np.ndarray, np.ndarray]:
        """Edge vectors D (3 edges, 3 comps, n) and F = Ds Dm⁻¹ (3, 3, n) of the chunk."""
        xe = np.take(xflat, self._dof[:, :, sl])                  # (4, 3, n)
        D = xe[1:] - xe[0]
        Di = self._Dinv[:, :, sl]
        F = D[0][:, None] * Di[0][None]                           # F_ij = Σ_k D_ki Dinv_kj
        F += D[1][:, None] * Di[1][None]
        F += D[2][:, None] * Di[2][None]
        return D, F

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

    def _piola_V(self, F: np.ndarray, R: np.ndarray, sl: slice) -> np.ndarray:
        """V R σ_local (3, 3, n) [N m] without forming S: since S = RᵀF is symmetric, R sym(S) = F
        and V R σ = 2μV F + (λV(tr S − 3) − 2μV) R, with tr S = Σ_ij R_ij F_ij."""
        prod = R * F
        trS = prod.sum(axis=(0, 1))
        muV = self._muV[sl]
        coef = self._lamV[sl] * (trS - 3.0) - 2.0 * muV
        P = F * (2.0 * muV)
        P += R * coef
        return P

    def _nodal(self, P: np.ndarray, sl: slice, out: np.ndarray) -> None:
        """Nodal forces f_a = P g_a into out (4, 3, n); P (3, 3, n) is V × (stress) × (frame)."""
        Di = self._Dinv[:, :, sl]
        f = out[1:]                                               # f_{k+1,i} = Σ_j P_ij Dinv_kj
        np.multiply(P[:, 0][None], Di[:, 0][:, None], out=f)
        f += P[:, 1][None] * Di[:, 1][:, None]
        f += P[:, 2][None] * Di[:, 2][:, None]
        np.add(f[0], f[1], out=out[0])
        out[0] += f[2]
        np.negative(out[0], out=out[0])

    # ------------------------------------------------------------------ forces
    def internal_forces(self, x: np.ndarray, v: np.ndarray | None, R: np.ndarray | None = None,
                        omega: np.ndarray | None = None, alpha: float = 0.0,
                        beta: float = 0.0) -> InternalForces:
        """Co-rotational elastic force and deformation-rate Rayleigh damping.

        Parameters
        ----------
        x : (N, 3) [m]  current node positions, world axes
        v : (N, 3) [m/s]  node velocities, world axes (None = at rest)
        R, omega : ignored (3-DOF nodes carry no orientation)
        alpha : [1/s]  mass-proportional coefficient (acts on each element's deformation rate)
        beta : [s]  stiffness-proportional coefficient

        Returns
        -------
        LazyInternalForces (an InternalForces)
            f_elastic (ndof,) [N]: restoring force, M a + f_elastic + f_damping = f_ext;
            f_damping (ndof,) [N]; K (ndof, ndof) [N/m]: Σ R Kₑ Rᵀ (the geometric term of ∂R/∂x
            is omitted, relative size |ε|); C (ndof, ndof) [N s/m]: ∂f_damping/∂v, exact
            (f_damping = C v).  K and C are assembled on first access.
        """
        alpha, beta = float(alpha), float(beta)
        xflat = self._check_positions(x)
        damp = v is not None and (alpha != 0.0 or beta != 0.0)
        if damp:
            vflat = self._check_positions(v, "v")
        E = self.n_elements
        fe = np.empty((4, 3, E))
        R_all = np.empty((3, 3, E))
        if damp:
            fd = np.empty((4, 3, E))
            FinvT_all = np.empty((3, 3, E))
            Theta_all = np.empty((3, 3, E)) if alpha != 0.0 else None
        for sl in self._chunks():
            D, F = self._gradient(xflat, sl)
            Rm, cofF, detF = _polar(F)
            R_all[:, :, sl] = Rm
            self._nodal(self._piola_V(F, Rm, sl), sl, fe[:, :, sl])
            if damp:
                _, Fd = self._gradient(vflat, sl)                 # Ḟ
                ok = detF >= _DET_SPATIAL
                if ok.all():
                    FinvT = cofF / detF
                else:
                    FinvT = np.where(ok, cofF / np.where(ok, detF, 1.0), Rm)
                FinvT_all[:, :, sl] = FinvT
                L = Fd[:, 0][:, None] * FinvT[:, 0][None]         # L = Ḟ F⁻¹
                L += Fd[:, 1][:, None] * FinvT[:, 1][None]
                L += Fd[:, 2][:, None] * FinvT[:, 2][None]
                d = L + L.transpose(1, 0, 2)
                d *= 0.5                                          # deformation rate sym(L)
                tau = d * ((2.0 * beta) * self._muV[sl])
                trd = (beta * self._lamV[sl]) * (d[0, 0] + d[1, 1] + d[2, 2])
                for i in range(3):
                    tau[i, i] += trd
                if alpha != 0.0:
                    ybar = 0.25 * (D[0] + D[1] + D[2])            # x̄ − x_0
                    Th = D[0][:, None] * D[0][None]
                    Th += D[1][:, None] * D[1][None]
                    Th += D[2][:, None] * D[2][None]
                    Th -= 4.0 * ybar[:, None] * ybar[None]        # Θ = Σ_a r_a r_aᵀ
                    Theta_all[:, :, sl] = Th
                    dT = _mul(d, Th)
                    dT += dT.transpose(1, 0, 2).copy()
                    dT *= 0.5 * alpha * self._c_damp[sl]
                    tau += dT
                self._nodal(_mul(tau, FinvT), sl, fd[:, :, sl])   # f_a = τ n_a = τ F⁻ᵀ g_a
        f_el = np.bincount(self._dof_flat, weights=fe.ravel(), minlength=self.ndof)
        f_d = (np.bincount(self._dof_flat, weights=fd.ravel(), minlength=self.ndof) if damp
               else np.zeros(self.ndof))

        G = self._G

        def rotate_gradients(A):                                  # (3,3,E) A -> A g_a (4,3,E)
            H = A[None, :, 0] * G[:, None, 0]
            H += A[None, :, 1] * G[:, None, 1]
            H += A[None, :, 2] * G[:, None, 2]
            return H

        def build_K():
            return self._assemble(self._stiffness_blocks(rotate_gradients(R_all), gg=self._gg))

        def build_C():
            if not damp:
                return self._assemble(np.zeros((10, 3, 3, E)))
            Nsp = rotate_gradients(FinvT_all)                     # spatial gradients n_a
            blk = self._stiffness_blocks(Nsp, scale=beta) if beta != 0.0 else np.zeros((10, 3, 3, E))
            if alpha != 0.0:
                blk += self._alpha_blocks(Nsp, Theta_all, alpha)
            return self._assemble(blk)

        return LazyInternalForces(f_el, f_d, build_K=build_K, build_C=build_C)

    # ------------------------------------------------------------------ stress
    def _local_stresses(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """σ_local (3, 3, E) [Pa] and R (3, 3, E) at positions x."""
        xflat = self._check_positions(x)
        E = self.n_elements
        sig = np.empty((3, 3, E))
        R_all = np.empty((3, 3, E))
        for sl in self._chunks():
            _, F = self._gradient(xflat, sl)
            Rm, _, _ = _polar(F)
            R_all[:, :, sl] = Rm
            sig[:, :, sl] = self._sigma_V(F, Rm, sl) / self._V[sl]
        return sig, R_all

    def stress(self, x: np.ndarray) -> np.ndarray:
        """(E, 3, 3) small-strain Cauchy-like stress [Pa] in world axes, R σ_local Rᵀ.

        σ_local = λ tr(ε) I + 2με of the co-rotated strain ε = sym(RᵀF) − I, constant per tet.
        """
        sig, Rm = self._local_stresses(x)
        return np.ascontiguousarray(_mul(_mul(Rm, sig), Rm.transpose(1, 0, 2)).transpose(2, 0, 1))

    def von_mises(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(E,) von Mises stress [Pa] of the co-rotated small-strain stress (constant per tet; R ignored)."""
        s, _ = self._local_stresses(x)
        return np.sqrt(0.5 * ((s[0, 0] - s[1, 1]) ** 2 + (s[1, 1] - s[2, 2]) ** 2 + (s[2, 2] - s[0, 0]) ** 2)
                       + 3.0 * (s[0, 1] ** 2 + s[1, 2] ** 2 + s[0, 2] ** 2))

    def inverted(self, x: np.ndarray) -> np.ndarray:
        """(E,) bool: elements with det F <= 0 at positions x (handled, but worth reporting)."""
        xflat = self._check_positions(x)
        out = np.empty(self.n_elements, dtype=bool)
        for sl in self._chunks():
            D, _ = self._gradient(xflat, sl)
            det = (D[0, 0] * (D[1, 1] * D[2, 2] - D[1, 2] * D[2, 1]) - D[0, 1] * (D[1, 0] * D[2, 2] - D[1, 2] * D[2, 0])
                   + D[0, 2] * (D[1, 0] * D[2, 1] - D[1, 1] * D[2, 0]))
            out[sl] = det * self._orient[sl] <= 0.0
        return out
