"""The contract every element group fulfils (Tanner 2001 §3: Mᵉ, Kᵉ, Cᵉ assembled into M0, K0, C0, eq. 22).

Global DOF numbering: node i owns DOFs [d*i, d*i + d) with d = ``dofs_per_node``:
d = 3 → (u_x, u_y, u_z) translations [m]; d = 6 → translations then a rotation vector
(θ_x, θ_y, θ_z) [rad] in world axes (an increment; nodal orientations are kept as rotation
matrices R_i, world ← node).  All quantities SI, world axes.

Co-rotational rule: elastic and damping forces depend only on the deformation measured in
each element's co-rotated frame, so any rigid motion (any size of rotation, any
translation, any constant-speed spin or drift) gives exactly zero elastic and damping force.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse as sp


@dataclass
class InternalForces:
    """Internal (restoring) forces of a group at one state; M a + f_elastic + f_damping = f_external.

    f_elastic, f_damping : (ndof,)  [N, N m]
    K : (ndof, ndof) sparse tangent of f_elastic w.r.t. the DOF increments (symmetric part suffices)
    C : (ndof, ndof) sparse tangent of f_damping w.r.t. the DOF velocities
    """

    f_elastic: np.ndarray
    f_damping: np.ndarray
    K: sp.csr_matrix
    C: sp.csr_matrix


class ElementGroup(Protocol):
    dofs_per_node: int
    n_nodes: int
    n_elements: int

    def mass_matrix(self, lumped: bool = False) -> sp.csr_matrix:
        """Mass matrix (ndof, ndof) of the translational (and, for d = 6, rotational) DOFs in the
        reference configuration.  For d = 3 it is exactly invariant under rigid motion."""

    def stiffness_matrix(self) -> sp.csr_matrix:
        """Linear stiffness K0 (ndof, ndof) in the reference configuration."""

    def internal_forces(self, x: np.ndarray, v: np.ndarray, R: np.ndarray | None = None,
                        omega: np.ndarray | None = None, alpha: float = 0.0,
                        beta: float = 0.0, tangent: bool = True) -> InternalForces:
        """Co-rotational elastic force and deformation-rate damping (Rayleigh α M + β K applied to the
        co-rotated deformation rate only) at positions x (N,3) [m], velocities v (N,3) [m/s], and for
        d = 6 nodal orientations R (N,3,3) and angular velocities omega (N,3) [rad/s], world axes.
        With ``tangent=False`` only the forces are computed (K = C = None)."""

    def strain_energy(self, x: np.ndarray, R: np.ndarray | None = None) -> float:
        """Elastic strain energy of the co-rotated deformation [J]."""

    def von_mises(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(n_elements,) maximum von Mises stress [Pa] in each element (co-rotated, small strain)."""

    def stress_measures(self, x: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """(n_elements, k) stress measures linear in the co-rotated deformation, invariant under rigid motion
        (beams: section resultants at both ends; tets: element-frame stress components)."""

    def von_mises_of(self, measures: np.ndarray) -> np.ndarray:
        """(…,) von Mises stress [Pa] from stress measures (…, k): von_mises = von_mises_of(stress_measures)."""

    def von_mises_gradient(self, measures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(von_mises_of(measures) (E,), its gradient in the measures (E, k)), closed form."""

    def element_volumes(self) -> np.ndarray:
        """(n_elements,) reference volumes [m³]."""
