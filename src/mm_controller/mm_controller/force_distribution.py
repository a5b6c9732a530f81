"""Force distribution among the robots as a QP (proxsuite, dense): tracking soft, safety hard (seed 001 §4–5).

Variables: G = [G_1; …; G_m], the wrench each grasp exerts on the object (force [N]; moment [N m] about the
grasp point; world axes).  The object's net wrench at its mass center is A G with A_k = [[I, 0], [[r_k]×, I]],
r_k = p_k − p_c.

    minimize   w_track ‖A G − W_req‖² + w_int ‖G − G_nom‖²
    subject to, per robot k (linearized at the current state, W_k = −G_k the load on its end effector):
      wheel normal forces      N_k + D_k (W_k − W_k⁰) ≥ N_min,k                      (no tipping)
      friction (aggregate)     |F_x| + |F_y| ≤ η Σ N   for the robot's total ground force (pyramid inside
                               the cone; the per-wheel cone is what the margins monitor reports)
      grasp force              |G_x| + |G_y| + |G_z| ≤ f_max (an octahedron inside the ball ‖G_f‖ ≤ f_max:
                               utilization ≤ 1)
      actuator torques         |u_k⁰ + U_k (G_k − G_k⁰)| ≤ u_max,k

W_req and G_nom come from the augmented-object model (eq. 23): G_nom is its distribution (plus any internal-
force setpoint, projected on the null space of A), W_req = A G_nom.  Without active constraints the QP returns
G_nom.  Each group of constraints can be switched off (``enabled``), to show that it matters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import proxsuite


def skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def object_wrench_map(grasp_points: np.ndarray, center: np.ndarray) -> np.ndarray:
    """A (6, 6m): grasp wrenches → the net wrench on the object at ``center``."""
    m = len(grasp_points)
    A = np.zeros((6, 6 * m))
    for k, p in enumerate(grasp_points):
        A[:3, 6 * k:6 * k + 3] = np.eye(3)
        A[3:, 6 * k:6 * k + 3] = skew(p - center)
        A[3:, 6 * k + 3:6 * k + 6] = np.eye(3)
    return A


@dataclass
class RobotLimits:
    """Linearized safety data of one robot at the current state (see the module docstring)."""

    normal: np.ndarray          # (w,) wheel normal forces at the load W⁰ [N]
    D: np.ndarray               # (w, 6) ∂N/∂W
    n_min: np.ndarray           # (w,) [N]
    ground_force: np.ndarray    # (2,) horizontal total ground force at W⁰ [N]; ∂/∂W_xy = −1
    friction: float             # η
    u0: np.ndarray              # (n_u,) efforts at G⁰ [N m]
    U: np.ndarray               # (n_u, 6) ∂u/∂G
    u_max: np.ndarray           # (n_u,) [N m]
    W0: np.ndarray              # (6,) the load the linearization is about


@dataclass
class Distribution:
    G: np.ndarray                       # (6m,)
    status: str
    tracking_residual: float            # ‖A G − W_req‖ [N, N m mixed]
    active: dict = field(default_factory=dict)  # constraint group -> True if any row is active


GROUPS = ("normal", "friction", "grasp_force", "torque")


def distribute(A: np.ndarray, W_req: np.ndarray, G_nom: np.ndarray, robots: list[RobotLimits],
               grasp_force_limit: float | None, enabled: dict | None = None,
               w_track: float = 1.0, w_int: float = 1e-4) -> Distribution:
    """Solve the distribution QP; ``enabled`` maps a group of GROUPS to False to drop it."""
    en = {g: True for g in GROUPS} if enabled is None else {g: enabled.get(g, True) for g in GROUPS}
    n = G_nom.size
    H = w_track * A.T @ A + w_int * np.eye(n)
    g = -w_track * A.T @ W_req - w_int * G_nom
    rows, ub, tags = [], [], []

    def add(row, bound, tag):
        rows.append(row)
        ub.append(bound)
        tags.append(tag)

    for k, r in enumerate(robots):
        s = slice(6 * k, 6 * k + 6)
        G0 = -r.W0
        if en["normal"]:
            # N + D (W − W⁰) ≥ N_min with W = −G:  D G ≤ N − N_min − D G⁰ ... written for G directly
            for j in range(len(r.normal)):
                row = np.zeros(n)
                row[s] = r.D[j]
                add(row, r.normal[j] - r.n_min[j] + r.D[j] @ G0, "normal")
        if en["friction"]:
            # F = F⁰ + (G − G⁰)_xy ;  ±F_x ± F_y − η ΣN(G) ≤ 0,  ΣN(G) = ΣN⁰ − Σ_j D_j (G − G⁰)
            dsum = r.D.sum(axis=0)
            for sx in (1.0, -1.0):
                for sy in (1.0, -1.0):
                    row = np.zeros(n)
                    row[s][0] += sx
                    row[s][1] += sy
                    row[s] += r.friction * dsum
                    bound = (-(sx * r.ground_force[0] + sy * r.ground_force[1]) + sx * G0[0] + sy * G0[1]
                             + r.friction * (r.normal.sum() + dsum @ G0))
                    add(row, bound, "friction")
        if en["grasp_force"] and grasp_force_limit is not None:
            for sx in (1.0, -1.0):
                for sy in (1.0, -1.0):
                    for sz in (1.0, -1.0):
                        row = np.zeros(n)
                        row[s][:3] = (sx, sy, sz)
                        add(row, grasp_force_limit, "grasp_force")
        if en["torque"]:
            for i in range(len(r.u0)):
                for sign in (1.0, -1.0):
                    row = np.zeros(n)
                    row[s] = sign * r.U[i]
                    add(row, r.u_max[i] - sign * (r.u0[i] - r.U[i] @ G0), "torque")
    C = np.array(rows) if rows else np.zeros((0, n))
    u = np.array(ub) if ub else np.zeros(0)
    qp = proxsuite.proxqp.dense.QP(n, 0, len(u))
    qp.settings.eps_abs = 1e-9
    qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.NO_INITIAL_GUESS
    qp.init(H, g, None, None, C if len(u) else None, -1e20 * np.ones(len(u)) if len(u) else None,
            u if len(u) else None)
    qp.solve()
    G = np.array(qp.results.x)
    status = str(qp.results.info.status).split(".")[-1]
    active = {grp: False for grp in GROUPS}
    if len(u):
        slack = u - C @ G
        for t, sl in zip(tags, slack):
            if sl < 1e-6 * max(1.0, abs(G).max()):
                active[t] = True
    return Distribution(G, status, float(np.linalg.norm(A @ G - W_req)), active)
