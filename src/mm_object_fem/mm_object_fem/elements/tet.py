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
orthogonal polar factor; the stopping rule uses det X − 1 ≥ ‖X − R‖₂ (``so3._polar_rotation``) and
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

Implementation: one compiled loop over the elements (``kernels.tet_forces_kernel``: polar decomposition,
force, damping and, when asked, the tangents K and C added straight into the data arrays of the group's fixed
CSR pattern, ``assembly.Pattern``), and ``kernels.tet_stress_kernel`` for stress and strain energy.  F is
formed from edge vectors (x_a − x_0), so a large common offset or drift costs no precision.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..assembly import Pattern
from ..kernels import tet_forces_kernel, tet_stress_kernel, tet_von_mises_kernel
from ..meshes import check_connected
from .base import InternalForces
from .material import check_material

_NO_GRADIENT = np.zeros((0, 6))
_NO_R = np.zeros((0, 3, 3))

__all__ = ["CorotationalTets"]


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
    K, C and the consistent M all have the same CSR pattern (``pattern``: 3×3 node blocks, sorted indices,
    explicit zeros kept), so sums like M + γhC + βh²K are sums of data arrays.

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
        young, poisson, density = check_material(young, poisson, density)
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

        # internal node order: ascending per tet (element matrices are order-free)
        Ts = np.sort(T, axis=1)
        Ps = X[Ts]
        Dm = (Ps[:, 1:] - Ps[:, :1]).transpose(0, 2, 1)
        Dinv = np.linalg.inv(Dm)                                  # (E, 3, 3): row k = g_{k+1}
        G = np.empty((self.n_elements, 4, 3))
        G[:, 1:] = Dinv
        G[:, 0] = -Dinv.sum(1)
        self._T = np.ascontiguousarray(Ts)                         # (E, 4)
        self._G = np.ascontiguousarray(G)                          # (E, 4, 3) [e, a, j] = ∂N_a/∂X_j [1/m]
        self._V = np.ascontiguousarray(np.abs(vol))
        self._c_damp = density * self._V / (20.0 if damping_mass == "consistent" else 4.0)
        self.pattern = Pattern((3 * Ts[:, :, None] + np.arange(3)).reshape(-1, 12), self.ndof)
        self.nnz = self.pattern.nnz
        self._K0 = None
        self._M = {}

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
                d = np.bincount(self._T.ravel(), weights=np.repeat(0.25 * m, 4), minlength=self.n_nodes)
                self._M[key] = sp.diags(np.repeat(d, 3), format="csr")
            else:
                blocks = (m[:, None, None] / 20.0) * np.kron(np.eye(4) + 1.0, np.eye(3))[None]
                self._M[key] = self.pattern.csr(self.pattern.assemble(blocks))
        return self._M[key].copy()

    def stiffness_matrix(self) -> sp.csr_matrix:
        """Linear stiffness K0 (ndof, ndof) [N/m] = Σ ∫BᵀDB dV in the reference configuration (the tangent at
        the reference, where R = I)."""
        if self._K0 is None:
            self._K0 = self.internal_forces(self.nodes0, None).K
        return self._K0.copy()

    def _check_positions(self, x: np.ndarray, name: str = "x") -> np.ndarray:
        """Validate (N, 3) finite positions (or velocities) and return them as a contiguous float array."""
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != (self.n_nodes, 3):
            raise ValueError(f"{name}: must have shape ({self.n_nodes}, 3) (got {x.shape})")
        if not np.isfinite(x).all():
            bad = int(np.flatnonzero(~np.isfinite(x).all(axis=1))[0])
            raise ValueError(f"{name}: node {bad} is not finite ({x[bad]})")
        return x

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
        tangent : when False only the forces are computed and K = C = None (residual-only calls)

        Returns
        -------
        InternalForces
            f_elastic (ndof,) [N]: restoring force, M a + f_elastic + f_damping = f_ext; it is
            exactly ∂(strain_energy)/∂x.  f_damping (ndof,) [N].  K (ndof, ndof) csr [N/m]:
            Σ R Kₑ Rᵀ, symmetric (the geometric term of ∂R/∂x is omitted, relative size |ε|).
            C (ndof, ndof) csr [N s/m]: ∂f_damping/∂v, exact (f_damping = C v), symmetric PSD.
        """
        x = self._check_positions(x)
        v = np.zeros_like(x) if v is None else self._check_positions(v, "v")
        f_el, f_d = np.empty(self.ndof), np.empty(self.ndof)
        K, C = (np.empty(self.nnz), np.empty(self.nnz)) if tangent else (np.empty(0), np.empty(0))
        self.forces_into(x, None, v, None, float(alpha), float(beta), tangent, f_el, f_d, K, C)
        if not tangent:
            return InternalForces(f_el, f_d, None, None)
        return InternalForces(f_el, f_d, self.pattern.csr(K), self.pattern.csr(C))

    def forces_into(self, x, R, v, omega, alpha: float, beta: float, tangent: bool, f_el, f_d, K_data, C_data
                    ) -> None:
        """:meth:`internal_forces` into preallocated arrays (contiguous float64, shapes unchecked: the
        integrator's hot path): f_el, f_d (ndof,), and with ``tangent`` the pattern data of K and C (nnz,)."""
        tet_forces_kernel(x, v, self._T, self._G, self._V, self.lam, self.mu, self._c_damp, alpha, beta,
                          1 if tangent else 0, self.pattern.scatter, f_el, f_d, K_data, C_data)

    # ------------------------------------------------------------------ stress
    def _stresses(self, x: np.ndarray, rotations: bool = False):
        """(σ_local (E, 6) [Pa], det F (E,), R (E, 3, 3) or None, strain energy [J]) (``kernels.tet_stress_kernel``)."""
        x = self._check_positions(x)
        E = self.n_elements
        sig, det = np.empty((E, 6)), np.empty(E)
        R = np.empty((E, 3, 3)) if rotations else _NO_R
        W = tet_stress_kernel(x, self._T, self._G, self._V, self.lam, self.mu, sig, det, R)
        return sig, det, (R if rotations else None), W

    def strain_energy(self, x: np.ndarray, R: np.ndarray | None = None) -> float:
        """Elastic strain energy [J] W = Σ_e V (μ ε:ε + ½ λ tr(ε)²) of the co-rotated strain.

        ε = sym(RᵀF) − I = S − I (polar stretch), so W is invariant under rigid motion, and
        f_elastic = ∂W/∂x exactly (with the polar R, dW = V σ : d(RᵀF) because σ S is symmetric).
        R is ignored (3-DOF nodes).
        """
        return float(self._stresses(x)[3])

    def stress(self, x: np.ndarray) -> np.ndarray:
        """(E, 3, 3) small-strain Cauchy-like stress [Pa] in world axes, R σ_local Rᵀ.

        σ_local = λ tr(ε) I + 2με of the co-rotated strain ε = sym(RᵀF) − I, constant per tet.
        """
        s, _, R, _ = self._stresses(x, rotations=True)
        S = s[:, [0, 3, 5, 3, 1, 4, 5, 4, 2]].reshape(-1, 3, 3)
        return np.einsum("eij,ejk,elk->eil", R, S, R)

    def von_mises(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(E,) von Mises stress [Pa] of the co-rotated small-strain stress (constant per tet; R ignored)."""
        return self.von_mises_of(self.stress_measures(x))

    def stress_measures(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(E, 6) co-rotated (element-frame) stress [σ_xx, σ_yy, σ_zz, σ_xy, σ_yz, σ_xz] [Pa]: linear in the
        co-rotated strain and invariant under rigid motion (R ignored)."""
        return self._stresses(x)[0]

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
        return self._stresses(x)[1] <= 0.0
