"""The augmented-object model of m mobile manipulators and a deformable object, Tanner 2001 eq. (23).

    Λ⊕ P̈ + μ⊕ + ν⊕ = F⊕,
    Λ⊕ = M0 + diag{Λ_k},  μ⊕ = C0 Ṗ + [μ_k],  ν⊕ = K0 (P − P_ref) + [ν_k],  F⊕ = [F_k] + F_i,

read as in docs/equations.md, errata (the paper adds matrices to vectors).  P = [p¹, θ¹, …, pᵐ, θᵐ] are the
grasp (operational) points: position [m] and orientation of each end-effector frame, world axes;
Ṗ, P̈ are [v; ω] and [a; α] at the grasp points (the convention of
``mm_dynamics.dynamics.operational_space``).  M0, C0, K0 are the object condensed at the grasp
coordinates (``mm_object_fem.grasp.condensed_at_grasps``, static condensation about the reference).

Large rigid motion (co-rotation): the condensed matrices are defined in the object's reference
orientation.  The object's rigid rotation R_o is the chordal mean of the grasp rotations
(R_k R_k0ᵀ); with R̄ = diag(R_o, …, R_o) the object terms are R̄ M0 R̄ᵀ, R̄ C0 R̄ᵀ Ṗ and
R̄ K0 δP_loc, where δP_loc is the grasp displacement from the reference measured in the co-rotated
frame.  A rigid motion of any size therefore gives ν = 0.  The object's own velocity-product
(centripetal) terms are not in eq. 23 and are left out, as in the seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mm_dynamics.geometry import block_rotation
from mm_dynamics.kernels import chordal_mean_rotation_kernel


def object_rotation(R_grasps: np.ndarray, R_grasps_ref: np.ndarray) -> np.ndarray:
    """Chordal mean R_o of R_k R_k0ᵀ (k = 1..m): the object's rigid rotation, world ← reference
    (``mm_dynamics.kernels.chordal_mean_rotation_kernel``)."""
    return chordal_mean_rotation_kernel(np.ascontiguousarray(R_grasps, dtype=float),
                                        np.ascontiguousarray(R_grasps_ref, dtype=float))


@dataclass
class AugmentedObject:
    """Λ⊕, μ⊕, ν⊕, F⊕ of eq. (23) at one instant (6m-dimensional, world axes at the grasp points)."""

    Lambda: np.ndarray
    mu: np.ndarray
    nu: np.ndarray
    F: np.ndarray

    def grasp_accelerations(self) -> np.ndarray:
        """P̈ = Λ⊕⁻¹ (F⊕ − μ⊕ − ν⊕)."""
        return np.linalg.solve(self.Lambda, self.F - self.mu - self.nu)


def augmented_object_model(M0: np.ndarray, C0: np.ndarray, K0: np.ndarray,
                           p_ref: np.ndarray, R_ref: np.ndarray,
                           p: np.ndarray, R: np.ndarray, Pdot: np.ndarray,
                           robots: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
                           F_i: np.ndarray | None = None, R_o: np.ndarray | None = None) -> AugmentedObject:
    """Assemble eq. (23).

    Parameters
    ----------
    M0, C0, K0 : (6m, 6m) condensed object at the grasps, reference orientation.
    p_ref, R_ref : (m, 3), (m, 3, 3) reference grasp positions [m] and orientations (object frame = world
        at the reference pose).
    p, R : (m, 3), (m, 3, 3) current grasp positions and orientations, world.
    Pdot : (6m,) current grasp twists [v; ω] [m/s, rad/s].
    robots : per grasp k, (Λ_k (6,6), μ_k (6,), ν_k (6,), F_k (6,)) from eq. (21).
    F_i : optional (6m,) external wrenches on the object at the grasp coordinates (F_i of eq. 23).
    R_o : optional ``object_rotation(R, R_ref)`` when the caller has it.
    """
    m = len(robots)
    Ro = object_rotation(R, R_ref) if R_o is None else R_o
    Rbar = block_rotation(Ro, 2 * m)
    t_o = p.mean(axis=0) - Ro @ p_ref.mean(axis=0)
    dP = np.empty((m, 2, 3))
    dP[:, 0] = (p - t_o) @ Ro - p_ref                          # R_oᵀ (p_k − t_o) − p_k,ref
    for k in range(m):
        dP[k, 1] = pin.log3(Ro.T @ R[k] @ R_ref[k].T)
    Lam = Rbar @ M0 @ Rbar.T
    mu = Rbar @ (C0 @ (Rbar.T @ Pdot))
    nu = Rbar @ (K0 @ dP.ravel())
    F = np.zeros(6 * m) if F_i is None else np.array(F_i, float)
    for k, (Lk, muk, nuk, Fk) in enumerate(robots):
        s = slice(6 * k, 6 * k + 6)
        Lam[s, s] += Lk
        mu[s] += muk
        nu[s] += nuk
        F[s] += Fk
    return AugmentedObject(0.5 * (Lam + Lam.T), mu, nu, F)
