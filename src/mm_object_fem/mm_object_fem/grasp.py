"""Grasps as rigid multi-point ties, and the object condensed at the grasp coordinates (Tanner 2001 §4).

A grasp g is the node set inside its region (``FEObject.grasp_nodes``) rigidly tied to an
end-effector frame at the grasp point P_g.  Linearized about the reference configuration, a
grasp twist increment (δp_g, δθ_g) moves grasped node i (offset r_i = X_i − P_g) by
δu_i = δp_g + δθ_g × r_i (and, for 6-DOF nodes, rotates it by δθ_i = δθ_g): δu_G = T δP.

Condensation (the seed sets q⁰ ≜ P): **static (Guyan) condensation**.  With master DOFs the
grasped ones and slaves s the rest, the slave field follows the masters statically,
u_s = −K_ss⁻¹ K_sG T δP, so Ψ = [T; −K_ss⁻¹ K_sG T] and M0 = ΨᵀMΨ, C0 = ΨᵀCΨ, K0 = ΨᵀKΨ
(6m × 6m, grasp-point coordinates P = [p¹, θ¹, …, pᵐ, θᵐ], world axes).  It is exact for
statics and accurate for motions well below the first internal (grasps-clamped) mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from mm_dynamics.errors import ConfigError

from .model import FEObject


def grasp_dofs(obj: FEObject, name: str) -> np.ndarray:
    """Global DOF indices of the nodes of grasp ``name`` (all d DOFs of each node)."""
    d = obj.dofs_per_node
    return (obj.grasp_nodes[name][:, None] * d + np.arange(d)[None, :]).ravel()


def grasp_transform(obj: FEObject, name: str, x: np.ndarray | None = None, p: np.ndarray | None = None
                    ) -> np.ndarray:
    """T (n_grasp_dofs, 6) with δu_G = T [δp; δθ] about node positions ``x`` (N, 3) and grasp point ``p`` (3,)
    (default: the reference ones): δu_i = δp − [r_i]× δθ with r_i = x_i − p (and δθ_i = δθ for 6-DOF nodes)."""
    x = obj.nodes0 if x is None else x
    p = obj.grasp_points[name] if p is None else p
    r = x[obj.grasp_nodes[name]] - p
    d = obj.dofs_per_node
    T = np.zeros((r.shape[0], d, 6))
    T[:, 0, 0] = T[:, 1, 1] = T[:, 2, 2] = 1.0
    T[:, 0, 4], T[:, 0, 5] = r[:, 2], -r[:, 1]          # −[r]× (δθ × r = −[r]× δθ)
    T[:, 1, 3], T[:, 1, 5] = -r[:, 2], r[:, 0]
    T[:, 2, 3], T[:, 2, 4] = r[:, 1], -r[:, 0]
    if d == 6:
        T[:, 3, 3] = T[:, 4, 4] = T[:, 5, 5] = 1.0
    return T.reshape(-1, 6)


@dataclass
class CondensedObject:
    """M0, C0, K0 "at P" for the augmented-object model (eq. 23), grasp order = spec order."""

    names: list[str]
    M0: np.ndarray
    C0: np.ndarray
    K0: np.ndarray
    Psi: sp.csr_matrix | np.ndarray  # (ndof, 6m) the static shapes


def condensed_at_grasps(obj: FEObject) -> CondensedObject:
    """Static (Guyan) condensation of M, C = αM + βK and K at the grasp coordinates."""
    names = [g.name for g in obj.spec.grasps]
    if not names:
        raise ConfigError(obj.spec.source, "grasps", "condensation needs at least one grasp")
    master = np.concatenate([grasp_dofs(obj, n) for n in names])
    if np.unique(master).size != master.size:
        raise ConfigError(obj.spec.source, "grasps", "grasp regions overlap (a node is in two grasps)")
    T = sp.block_diag([grasp_transform(obj, n) for n in names]).tocsr()
    K = obj.group.stiffness_matrix().tocsr()
    slave = np.setdiff1d(np.arange(obj.ndof), master)
    Kss = K[slave][:, slave].tocsc()
    KsG = K[slave][:, master]
    rhs = -(KsG @ T).toarray()
    try:
        us = spla.splu(Kss).solve(rhs)
    except RuntimeError:
        raise ConfigError(obj.spec.source, "grasps",
                          "the grasps leave a rigid motion of the object free (K_ss singular)") from None
    Psi = np.zeros((obj.ndof, T.shape[1]))
    Psi[master] = T.toarray()
    Psi[slave] = us
    M0 = Psi.T @ (obj.M @ Psi)
    K0 = Psi.T @ (K @ Psi)
    C0 = Psi.T @ (obj.damping_matrix() @ Psi)
    sym = lambda A: 0.5 * (A + A.T)
    return CondensedObject(names, sym(M0), sym(C0), sym(K0), Psi)
