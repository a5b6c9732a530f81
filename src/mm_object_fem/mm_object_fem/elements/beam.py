"""Co-rotational 3D frame elements (two nodes, 6 DOF per node) for long carried objects.

Logs, pipes, hoses and polymer beams carried by robots see small strains and large rigid motion.
:class:`CorotationalBeams` fulfils :class:`mm_object_fem.elements.base.ElementGroup` with
``dofs_per_node = 6``.

Degrees of freedom and frames
-----------------------------
Node i owns DOFs ``[6 i, 6 i + 6)``: translations (u_x, u_y, u_z) [m] then a rotation-vector
increment (θ_x, θ_y, θ_z) [rad] in **world** axes, applied on the left:
``R_i ← exp(skew(δθ_i)) R_i``.  R_i (N, 3, 3) maps node-body axes to world axes and is the
identity in the reference configuration, so the node-body frame coincides with world axes there.
Angular velocities ``omega`` (N, 3) [rad/s] are in world axes (``Ṙ_i = skew(ω_i) R_i``).

Element reference frame E0 = [e1 e2 e3] (world ← local): e1 along the segment, e2 = up × e1
normalized (horizontal for a horizontal beam: the *width* direction of a rectangular section),
e3 = e1 × e2 (vertical for a horizontal beam: the *height* direction).  A segment (anti)parallel to
``up`` uses the world axis least aligned with it in place of ``up``.

Formulation (element-independent co-rotational, Battini & Pacoste 2002)
----------------------------------------------------------------------
Current element frame R_r = [r1 r2 r3]:  r1 = (x_b − x_a)/l,  q = ½(R_a E0 ĵ + R_b E0 ĵ) (mean of the
two nodal section y axes: the mean rotation fixes the twist), r3 = r1 × q/|r1 × q|, r2 = r3 × r1.
Local deformational displacements (7 per element):

    ū = l − l0,    θ̄_a = log(R_rᵀ R_a E0),    θ̄_b = log(R_rᵀ R_b E0).

Local force f_l = K_l p_l with K_l the 7×7 deformational part of the standard 12×12 linear frame
stiffness (axial EA/l0, torsion GJ/l0, bending in the local x-y plane with I_z and in the local x-z
plane with I_y; Euler–Bernoulli by default, Timoshenko with the Przemieniecki shear parameter
Φ = 12 E I/(κ G A l0²) and Cowper's κ if ``timoshenko=True``).  The global force is
f_g = Bᵀ B_aᵀ f_l, B_a = diag(1, T_s⁻¹(θ̄_a), T_s⁻¹(θ̄_b)) (T_s⁻¹ = inverse left Jacobian of SO(3))
and B the exact variation δ[ū, R_rᵀ δw_a − ω_r, R_rᵀ δw_b − ω_r] of the frame.  The returned tangent
is the *consistent* one, K = Bᵀ K_a B + K_m (material + geometric, exact derivative of f_g with
respect to the DOF increments; non-symmetric away from the reference, in the spin parametrization);
``tangent="material"`` returns only B_lᵀ K_l B_l (≈ R K Rᵀ), which is exact at zero internal force.
At the reference the consistent tangent equals :meth:`CorotationalBeams.stiffness_matrix`.

Damping acts on the co-rotated deformation rate only:
f_d = β B_lᵀ K_l (B_l v) + α Pᵀ M_e P v, with B_l v the rate of the local deformations and P v the
nodal velocities minus the element's rigid velocity field (mean velocity of the two nodes plus the
frame spin ω_r × (x − x_c), nodal spins minus ω_r).  Rigid translation or spin at any constant
speed therefore gives exactly zero damping force (to round-off).  C = β B_lᵀ K_l B_l + α Pᵀ M_e P.

References
----------
* J.-M. Battini, C. Pacoste, "Co-rotational beam elements with warping effects in instability
  problems", Comput. Methods Appl. Mech. Engrg. 191 (2002) 1755–1789.
* M. A. Crisfield, "A consistent co-rotational formulation for non-linear, three-dimensional,
  beam-elements", Comput. Methods Appl. Mech. Engrg. 81 (1990) 131–150.
* S. P. Timoshenko, J. N. Goodier, *Theory of Elasticity*, 3rd ed., McGraw-Hill 1970, §109
  (torsion of a rectangular bar: J and τ_max series).
* G. R. Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl. Mech. 33 (1966) 335.
* J. S. Przemieniecki, *Theory of Matrix Structural Analysis*, McGraw-Hill 1968 (12×12 frame K).
"""

from __future__ import annotations


import numpy as np
import scipy.sparse as sp

from ..assembly import Pattern
from ..kernels import beam_deformations_kernel, beam_forces_kernel, beam_von_mises_kernel
from .base import InternalForces
from .material import check_material

_NO_GRADIENT = np.zeros((0, 8))

__all__ = ["CorotationalBeams"]


# ----------------------------------------------------------------------------------------------
# Element group
# ----------------------------------------------------------------------------------------------

class CorotationalBeams:
    """Co-rotational two-node 3D frame elements (6 DOF per node), small strain, any rigid motion.

    Parameters
    ----------
    nodes0 : (N, 3) array_like
        Reference node positions [m], world axes.
    segments : (E, 2) array_like of int
        Node indices (a, b) of each element; the element's local x runs from a to b.
    section : RectangularSection | CircularSection | TubeSection
        Uniform cross-section; for a rectangle ``width`` lies along local y = up × x (horizontal) and
        ``height`` along local z.
    young : float
        Young's modulus E [Pa], > 0.
    poisson : float
        Poisson ratio ν, −1 < ν < 0.5; G = E/(2(1+ν)).
    density : float
        Mass density ρ [kg/m³], > 0.
    up : (3,) array_like, default (0, 0, 1)
        World vector that fixes the local y axis (y = up × x normalized).  Segments parallel to it
        use the world axis least aligned with them instead.
    timoshenko : bool, default False
        False: Euler–Bernoulli bending (no shear deformation).  True: Timoshenko shear correction
        (Przemieniecki's shear-flexible 12×12 stiffness with Cowper's κ).
    tangent : {"consistent", "material"}, default "consistent"
        Tangent returned by :meth:`internal_forces` (see module docstring).

    Attributes
    ----------
    dofs_per_node = 6, n_nodes, n_elements, lengths0 (E,) [m], frames0 (E, 3, 3) world ← local,
    area [m²], Iy, Iz, J [m⁴], shear_modulus [Pa].
    """

    dofs_per_node = 6

    def __init__(self, nodes0, segments, section, young: float, poisson: float, density: float,
                 up=(0.0, 0.0, 1.0), *, timoshenko: bool = False, tangent: str = "consistent"):
        X = np.asarray(nodes0, dtype=float)
        if X.ndim != 2 or X.shape[1] != 3 or X.shape[0] < 2:
            raise ValueError(f"nodes0: expected shape (N >= 2, 3), got {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("nodes0: non-finite coordinates")
        seg_in = np.asarray(segments)
        if seg_in.ndim != 2 or seg_in.shape[1] != 2 or seg_in.shape[0] < 1:
            raise ValueError(f"segments: expected shape (E >= 1, 2), got {seg_in.shape}")
        if not np.issubdtype(seg_in.dtype, np.integer):
            if not np.all(np.equal(np.mod(seg_in, 1), 0)):
                raise ValueError("segments: node indices must be integers")
        seg = seg_in.astype(np.int64)
        n = X.shape[0]
        for e, (a, b) in enumerate(seg):
            if not (0 <= a < n and 0 <= b < n):
                raise ValueError(f"segment {e}: node index out of range 0..{n - 1} ({a}, {b})")
        young, poisson, density = check_material(young, poisson, density)
        for attr in ("area", "Iy", "Iz", "J", "c_y", "c_z", "stress_kernel_params"):
            if not hasattr(section, attr):
                raise ValueError(f"section: {type(section).__name__} lacks '{attr}'")
        if tangent not in ("consistent", "material"):
            raise ValueError(f"tangent: must be 'consistent' or 'material' (got {tangent!r})")
        up = np.asarray(up, dtype=float).reshape(-1)
        if up.shape != (3,) or not np.all(np.isfinite(up)) or np.linalg.norm(up) == 0.0:
            raise ValueError(f"up: must be a finite non-zero 3-vector (got {up!r})")
        up = up / np.linalg.norm(up)

        d = X[seg[:, 1]] - X[seg[:, 0]]
        L0 = np.linalg.norm(d, axis=1)
        scale = max(float(np.ptp(X, axis=0).max()), 1.0)
        for e in np.flatnonzero(L0 <= 1e-12 * scale):
            raise ValueError(f"segment {e}: zero length (nodes {seg[e, 0]} and {seg[e, 1]})")
        used = np.zeros(n, dtype=bool)
        used[seg.ravel()] = True
        for i in np.flatnonzero(~used):
            raise ValueError(f"node {i}: not connected to any segment (singular mass and stiffness)")

        e1 = d / L0[:, None]
        ref = np.broadcast_to(up, e1.shape).copy()
        y = np.cross(ref, e1)
        ny = np.linalg.norm(y, axis=1)
        par = ny < 1e-6
        if np.any(par):  # segment parallel to `up`: world axis least aligned with the segment
            k = np.argmin(np.abs(e1[par]), axis=1)
            ref[par] = np.eye(3)[k]
            y[par] = np.cross(ref[par], e1[par])
            ny[par] = np.linalg.norm(y[par], axis=1)
        e2 = y / ny[:, None]
        e3 = np.cross(e1, e2)
        self.frames0 = np.stack([e1, e2, e3], axis=2)  # (E,3,3) columns = local axes, world ← local

        self.nodes0 = X
        self.segments = seg
        self.section = section
        self.young, self.poisson, self.density = float(young), float(poisson), float(density)
        self.shear_modulus = self.young / (2.0 * (1.0 + self.poisson))
        self.timoshenko = bool(timoshenko)
        self.tangent = tangent
        self.n_nodes = n
        self.n_elements = seg.shape[0]
        self.lengths0 = L0
        self.area, self.Iy, self.Iz, self.J = (float(section.area), float(section.Iy),
                                               float(section.Iz), float(section.J))
        for name, val in (("area", self.area), ("Iy", self.Iy), ("Iz", self.Iz), ("J", self.J)):
            if not np.isfinite(val) or val <= 0.0:
                raise ValueError(f"section {name}: must be > 0 (got {val!r})")
        self._tau_per_T = float(section.torsion_stress_per_torque)
        self._stress_params = tuple(section.stress_kernel_params())

        self._Kloc12 = self._local_stiffness12()                     # (E,12,12) local axes
        idx7 = np.array([6, 3, 4, 5, 9, 10, 11])
        self._K7 = np.ascontiguousarray(self._Kloc12[:, idx7][:, :, idx7])  # (E,7,7)

        # DOF map and the group's CSR pattern (12×12 element blocks)
        nd = 6 * n
        base = np.stack([6 * seg[:, 0], 6 * seg[:, 1]], axis=1)
        self._dofs = (base[:, :, None] + np.arange(6)).reshape(-1, 12)  # (E,12)
        self.pattern = Pattern(self._dofs, nd)
        self._ndof = nd

        # mass: translational linear-interpolation consistent mass and nodal rotary inertia
        rho = self.density
        self._m_e = rho * self.area * L0                              # (E,) element mass [kg]
        Ip = self.Iy + self.Iz
        self._rot_diag_e = 0.5 * rho * L0[:, None] * np.array([Ip, self.Iy, self.Iz])  # (E,3)
        Re_loc = np.einsum("eij,ej,ekj->eik", self.frames0, self._rot_diag_e, self.frames0)
        Jb = np.zeros((n, 3, 3))
        np.add.at(Jb, seg[:, 0], Re_loc)
        np.add.at(Jb, seg[:, 1], Re_loc)
        self._J_body = Jb
        self._y0 = self.frames0[:, :, 1].copy()                     # (E,3) reference local y
        self._frames0_c = np.ascontiguousarray(self.frames0)

    # ------------------------------------------------------------------------------------------
    # Linear pieces
    # ------------------------------------------------------------------------------------------

    def _local_stiffness12(self) -> np.ndarray:
        """Standard 12×12 frame stiffness in local axes, DOF order (u, v, w, θx, θy, θz) × 2 nodes."""
        E_, G = self.young, self.shear_modulus
        A, Iy, Iz, J = self.area, self.Iy, self.Iz, self.J
        L = self.lengths0
        if self.timoshenko:
            kappa = float(self.section.shear_coefficient(self.poisson))
            phi_y = 12.0 * E_ * Iz / (kappa * G * A * L ** 2)   # bending in x-y (v, θz)
            phi_z = 12.0 * E_ * Iy / (kappa * G * A * L ** 2)   # bending in x-z (w, θy)
        else:
            phi_y = phi_z = np.zeros_like(L)
        K = np.zeros((L.size, 12, 12))
        ka, kt = E_ * A / L, G * J / L
        K[:, 0, 0] = K[:, 6, 6] = ka
        K[:, 0, 6] = -ka
        K[:, 3, 3] = K[:, 9, 9] = kt
        K[:, 3, 9] = -kt
        a = E_ * Iz / (L ** 3 * (1.0 + phi_y))
        K[:, 1, 1] = K[:, 7, 7] = 12 * a
        K[:, 1, 7] = -12 * a
        K[:, 1, 5] = K[:, 1, 11] = 6 * L * a
        K[:, 5, 7] = K[:, 7, 11] = -6 * L * a
        K[:, 5, 5] = K[:, 11, 11] = (4 + phi_y) * L ** 2 * a
        K[:, 5, 11] = (2 - phi_y) * L ** 2 * a
        b = E_ * Iy / (L ** 3 * (1.0 + phi_z))
        K[:, 2, 2] = K[:, 8, 8] = 12 * b
        K[:, 2, 8] = -12 * b
        K[:, 2, 4] = K[:, 2, 10] = -6 * L * b
        K[:, 4, 8] = K[:, 8, 10] = 6 * L * b
        K[:, 4, 4] = K[:, 10, 10] = (4 + phi_z) * L ** 2 * b
        K[:, 4, 10] = (2 - phi_z) * L ** 2 * b
        iu = np.triu_indices(12, 1)
        K[:, iu[1], iu[0]] = K[:, iu[0], iu[1]]
        return K

    def _assemble(self, blocks: np.ndarray) -> sp.csr_matrix:
        return self.pattern.csr(self.pattern.assemble(blocks))

    def stiffness_matrix(self) -> sp.csr_matrix:
        """Linear stiffness K0 (6N, 6N) [N/m, N, N m/rad] in the reference configuration, world axes
        (Tᵀ-rotated 12×12 local frame stiffness; equals the consistent CR tangent at the reference)."""
        T = np.zeros((self.n_elements, 12, 12))
        for k in range(4):
            T[:, 3 * k:3 * k + 3, 3 * k:3 * k + 3] = self.frames0
        return self._assemble(T @ self._Kloc12 @ np.swapaxes(T, 1, 2))

    def rotary_inertia_body(self) -> np.ndarray:
        """(N, 3, 3) nodal rotary inertia [kg m²] in the node-body frame: Σ over the node's elements of
        E0 diag(ρ l0/2 · (I_y + I_z, I_y, I_z)) E0ᵀ (diagonal for a straight world-aligned beam).
        In the current configuration the world inertia is R_i J_i R_iᵀ."""
        return self._J_body.copy()

    def _element_mass_blocks(self, lumped: bool) -> np.ndarray:
        """(E,12,12) element mass in the reference configuration: translational part + per-element share of the
        rotary inertia."""
        Ee = self.n_elements
        Me = np.zeros((Ee, 12, 12))
        I3 = np.eye(3)
        m = self._m_e
        if lumped:
            tr = [[0.5, 0.0], [0.0, 0.5]]
        else:
            tr = [[1.0 / 3.0, 1.0 / 6.0], [1.0 / 6.0, 1.0 / 3.0]]
        for i in range(2):
            for j in range(2):
                Me[:, 6 * i:6 * i + 3, 6 * j:6 * j + 3] = (m * tr[i][j])[:, None, None] * I3
        for i in range(2):
            Me[:, 6 * i + 3:6 * i + 6, 6 * i + 3:6 * i + 6] = np.einsum(
                "eij,ej,ekj->eik", self.frames0, self._rot_diag_e, self.frames0)
        return Me

    def mass_matrix(self, lumped: bool = False) -> sp.csr_matrix:
        """Mass matrix (6N, 6N) in the reference configuration [kg, kg m²].

        Translations: linear-interpolation consistent mass ρ A l0/6 [[2, 1], [1, 2]] ⊗ I3 per element
        (``lumped=False``) or ρ A l0/2 at each end (``lumped=True``).  Both are exactly invariant
        under rigid rotation (⊗ I3) and sum to ρ A L; the Hermite translation–rotation coupling terms
        of the cubic consistent mass are deliberately left out for that reason.
        Rotations: the nodal rotary inertia of :meth:`rotary_inertia_body` (node-body frame =
        world at the reference), identical for both options.
        """
        return self._assemble(self._element_mass_blocks(lumped))

    def element_volumes(self) -> np.ndarray:
        """(E,) reference element volumes A l0 [m³]."""
        return self.area * self.lengths0

    # ------------------------------------------------------------------------------------------
    # Co-rotational kinematics
    # ------------------------------------------------------------------------------------------

    def _check_state(self, x, R, v=None, omega=None):
        n = self.n_nodes
        x = np.asarray(x, dtype=float)
        if x.shape != (n, 3):
            raise ValueError(f"x: expected shape ({n}, 3), got {x.shape}")
        if R is None:
            R = np.broadcast_to(np.eye(3), (n, 3, 3))
        else:
            R = np.asarray(R, dtype=float)
            if R.shape != (n, 3, 3):
                raise ValueError(f"R: expected shape ({n}, 3, 3), got {R.shape}")
        out = [x, R]
        if v is not None or omega is not None:
            v = np.zeros((n, 3)) if v is None else np.asarray(v, dtype=float)
            omega = np.zeros((n, 3)) if omega is None else np.asarray(omega, dtype=float)
            if v.shape != (n, 3):
                raise ValueError(f"v: expected shape ({n}, 3), got {v.shape}")
            if omega.shape != (n, 3):
                raise ValueError(f"omega: expected shape ({n}, 3), got {omega.shape}")
            out += [v, omega]
        return out

    def _deformations(self, x, R) -> np.ndarray:
        """(E, 7) local deformations at state (x, R) (``kernels.beam_deformations_kernel``)."""
        x = np.ascontiguousarray(x, dtype=float)
        p = np.empty((self.n_elements, 7))
        bad = beam_deformations_kernel(x, np.ascontiguousarray(R, dtype=float), self.segments, self._y0,
                                       self._frames0_c, self.lengths0, p)
        if bad:
            self._raise_bad_segment(x, bad - 1)
        return p

    def local_deformations(self, x, R=None) -> np.ndarray:
        """(E, 7) local deformational displacements [ū [m], θ̄_a (3) [rad], θ̄_b (3) [rad]] in each
        element's co-rotated frame (x along the chord)."""
        x, R = self._check_state(x, R)
        return self._deformations(x, R)

    def section_forces(self, x, R=None) -> np.ndarray:
        """(E, 2, 4) section resultants at the two element ends, co-rotated local axes:
        [N (tension > 0) [N], T (torsion) [N m], M_y [N m], M_z [N m]] (small-strain, K_l p_l)."""
        x, R = self._check_state(x, R)
        f = np.einsum("eij,ej->ei", self._K7, self._deformations(x, R))
        out = np.empty((self.n_elements, 2, 4))
        out[:, 0, 0] = out[:, 1, 0] = f[:, 0]
        out[:, 0, 1:] = -f[:, 1:4]   # the section at end a carries minus the moment applied to node a
        out[:, 1, 1:] = f[:, 4:7]
        return out

    # ------------------------------------------------------------------------------------------
    # Forces
    # ------------------------------------------------------------------------------------------

    def internal_forces(self, x: np.ndarray, v: np.ndarray, R: np.ndarray | None = None,
                        omega: np.ndarray | None = None, alpha: float = 0.0,
                        beta: float = 0.0, tangent: bool = True) -> InternalForces:
        """Co-rotational elastic and deformation-rate damping forces.

        Parameters
        ----------
        x : (N, 3)  node positions [m], world.
        v : (N, 3)  node velocities [m/s], world.
        R : (N, 3, 3) nodal orientations (world ← node), identity if None.
        omega : (N, 3) nodal angular velocities [rad/s], world; zero if None.
        alpha, beta : Rayleigh coefficients [1/s], [s] applied to the co-rotated deformation rate.
        tangent : when False, K and C are not assembled (returned as None): residual-only calls.

        Returns
        -------
        InternalForces with f_elastic, f_damping (6N,) [N, N m] (per node: force then moment, world),
        K (6N, 6N) the tangent of f_elastic w.r.t. (δu, δθ) increments (consistent by default, see
        ``tangent``), C (6N, 6N) = ∂f_damping/∂(v, ω) at fixed positions/orientations.
        """
        x, R, v, omega = self._check_state(x, R, v, omega)
        nd, nnz = self._ndof, self.pattern.nnz
        f_el, f_d = np.empty(nd), np.empty(nd)
        K = np.empty(nnz if tangent else 0)
        C = np.empty(nnz if tangent else 0)
        self.forces_into(np.ascontiguousarray(x), np.ascontiguousarray(R), np.ascontiguousarray(v),
                         np.ascontiguousarray(omega), float(alpha), float(beta), tangent, f_el, f_d, K, C)
        return InternalForces(f_elastic=f_el, f_damping=f_d, K=self.pattern.csr(K) if tangent else None,
                              C=self.pattern.csr(C) if tangent else None)

    def forces_into(self, x, R, v, omega, alpha: float, beta: float, tangent: bool, f_el, f_d, K_data, C_data
                    ) -> None:
        """:meth:`internal_forces` into preallocated arrays (contiguous float64, shapes unchecked: the
        integrator's hot path): f_el, f_d (6N,), and with ``tangent`` the pattern data of K and C (nnz,)."""
        level = (2 if self.tangent == "consistent" else 1) if tangent else 0
        bad = beam_forces_kernel(x, R, v, omega, self.segments, self._y0, self._frames0_c, self.lengths0, self._K7,
                                 self._m_e, self._rot_diag_e, alpha, beta, level, self.pattern.scatter,
                                 f_el, f_d, K_data, C_data)
        if bad:
            self._raise_bad_segment(x, bad - 1)

    def _raise_bad_segment(self, x: np.ndarray, e: int) -> None:
        """The error of a segment the kernels rejected: a diverged state (non-finite or overflowing positions) or a
        segment collapsed to zero length."""
        a, b = self.segments[e]
        d = x[b] - x[a]
        with np.errstate(over="ignore", invalid="ignore"):
            if not (np.all(np.isfinite(x[[a, b]])) and np.isfinite(d @ d)):
                raise FloatingPointError(f"segment {e}: non-finite current length (nodes {a}, {b}): diverged state")
        raise ValueError(f"segment {e}: zero current length")

    def strain_energy(self, x: np.ndarray, R: np.ndarray | None = None) -> float:
        """Elastic strain energy ½ Σ p_eᵀ K_e p_e of the co-rotated local deformations [J]."""
        x, R = self._check_state(x, R)
        p = self._deformations(x, R)
        return float(0.5 * np.einsum("ei,eij,ej->", p, self._K7, p))

    # ------------------------------------------------------------------------------------------
    # Stress
    # ------------------------------------------------------------------------------------------

    def von_mises(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(E,) maximum von Mises stress [Pa] per element, co-rotated small-strain recovery.

        At both end sections: σ_max = peak |σ| over the section from N and both bending moments
        (rectangle: the 4 corners, |N|/A + |M_y| c_z/I_y + |M_z| c_y/I_z; circle/tube: exact outer
        perimeter), τ = peak St Venant torsional shear (rectangle: mid long side, Timoshenko–Goodier
        series; circle/tube: T r_o/J), combined as sqrt(σ_max² + 3 τ²).  Approximation: the peaks of
        σ and τ are combined as if they occurred at the same fiber (conservative for a rectangle,
        where the corner τ is actually 0), and transverse shear stresses from shear forces are
        neglected (Euler–Bernoulli).
        """
        return self.von_mises_of(self.stress_measures(x, R))

    def stress_measures(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(E, 8) the section resultants of both ends, [N, T, M_y, M_z] × (end a, end b) [N, N m]: linear in
        the co-rotated deformation and invariant under rigid motion; ``von_mises_of`` turns them into stress."""
        return self.section_forces(x, R).reshape(self.n_elements, 8)

    def von_mises_of(self, measures: np.ndarray) -> np.ndarray:
        """(…,) maximum von Mises stress [Pa] of the elements from their stress measures (…, 8) (see von_mises;
        ``kernels.beam_von_mises_kernel``)."""
        m = np.asarray(measures, dtype=float)
        kind, inv_area, k_y, k_z = self._stress_params
        vm = beam_von_mises_kernel(np.ascontiguousarray(m.reshape(-1, 8)), kind, inv_area, k_y, k_z,
                                   self._tau_per_T, _NO_GRADIENT)
        return vm.reshape(m.shape[:-1])

    def von_mises_gradient(self, measures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(vm (E,), ∂vm/∂measures (E, 8)) in closed form: at the end section with the larger stress (the first
        on a tie, as max() counts it), ∂vm = (σ ∂σ + 3 τ ∂τ)/vm with ∂τ/∂T = sign(T) τ/T; zero elsewhere and
        where vm = 0 (``kernels.beam_von_mises_kernel``)."""
        m = np.ascontiguousarray(np.asarray(measures, dtype=float).reshape(-1, 8))
        grad = np.empty_like(m)
        kind, inv_area, k_y, k_z = self._stress_params
        return beam_von_mises_kernel(m, kind, inv_area, k_y, k_z, self._tau_per_T, grad), grad
