"""Force distribution among the robots as a QP (daqp, dense active set): tracking soft, safety hard (Tanner 2001 §4–5).

Variables: G = [G_1; …; G_m], the wrench each grasp exerts on the object (force [N]; moment [N m] about the
grasp point; world axes).  The object's net wrench at its mass center is A G with A_k = [[I, 0], [[r_k]×, I]],
r_k = p_k − p_c.

    minimize   w_track ‖A G − W_req‖² + w_int ‖G − G_nom‖² + w_smooth ‖G − G_prev‖²
    subject to, per robot k (linearized at the current state, W_k = −G_k the load on its end effector):
      wheel normal forces      N_k + D_k (W_k − W_k⁰) ≥ N_min,k                      (no tipping)
      friction, every wheel    |F_long| + |F_lat| ≤ η F_n  (pyramid inside the cone |F_t| ≤ η F_n), with the
                               tangential forces' sensitivity to G through the rolling-constraint multipliers
                               (the end-effector load and the efforts it changes)
      grasp force              |G_x| + |G_y| + |G_z| ≤ f_max (an octahedron inside the ball ‖G_f‖ ≤ f_max:
                               utilization ≤ 1)
      actuator torques         |u_k⁰ + U_k (G_k − G_k⁰)| ≤ u_max,k
    and, for the team (the object couples every grasp):
      element stress           vm_e + a_e (G − G_now) ≤ σ_max, the von Mises stress of every element
                               linearized in the grasp wrenches at the object's current state
                               (mm_object_fem.limits.StressSensitivity; utilization ≤ 1)

W_req and G_nom come from the augmented-object model (eq. 23): G_nom is its distribution (plus any internal-
force setpoint, projected on the null space of A), W_req = A G_nom.  Without active constraints the QP returns
G_nom.  Each group of constraints can be switched off (``enabled``), to show that it matters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import daqp

from .kernels import robot_rows_kernel, row_violation_kernel


def object_wrench_map(grasp_points: np.ndarray, center: np.ndarray) -> np.ndarray:
    """A (6, 6m): grasp wrenches → the net wrench on the object at ``center``."""
    m = len(grasp_points)
    A = np.tile(np.eye(6), m)                                # force and moment pass through: [I 0; · I]
    r = np.asarray(grasp_points, float) - center             # the moment of the force: [r]× per grasp
    A[3, 1::6], A[3, 2::6] = -r[:, 2], r[:, 1]
    A[4, 0::6], A[4, 2::6] = r[:, 2], -r[:, 0]
    A[5, 0::6], A[5, 1::6] = -r[:, 1], r[:, 0]
    return A


@dataclass
class RobotLimits:
    """Linearized safety data of one robot at the current state (see the module docstring)."""

    normal: np.ndarray          # (w,) wheel normal forces at the load W⁰ [N]
    D: np.ndarray               # (w, 6) ∂N/∂W
    n_min: np.ndarray           # (w,) [N]
    tangential: np.ndarray      # (2w,) [longitudinal, lateral] ground force of every wheel at W⁰ [N]
    T: np.ndarray               # (2w, 6) ∂tangential/∂G
    friction: float             # η
    u0: np.ndarray              # (n_u,) efforts at G⁰ [N m]
    U: np.ndarray               # (n_u, 6) ∂u/∂G
    u_max: np.ndarray           # (n_u,) [N m]
    W0: np.ndarray              # (6,) the load the linearization is about


MAX_ITER = 2000        # active-set iterations per solve (the shipped scenarios need far fewer)
VIOLATION_TOL = 1e-6   # a returned solution violating a row by more than this share of its scale is flagged


@dataclass
class Distribution:
    G: np.ndarray                       # (6m,)
    status: str
    tracking_residual: float            # ‖A G − W_req‖ [N, N m mixed]
    active: dict = field(default_factory=dict)  # constraint group -> True if any row is active
    violation: dict = field(default_factory=dict)  # group -> max scaled violation of G (constraint_violation)
    least_violation: bool = False       # the QP had no solution within VIOLATION_TOL: G is the least-violation one

    @property
    def max_violation(self) -> float:
        return max(self.violation.values(), default=0.0)

    @staticmethod
    def flags_from_vector(x: np.ndarray) -> tuple[bool, dict]:
        """(least-violation flag, violation per group) back from a ``vector()``."""
        k = 3 + len(GROUPS)
        return bool(x[1]), dict(zip(GROUPS, (float(v) for v in x[k:k + len(GROUPS)])))

    def vector(self) -> np.ndarray:
        """[max violation, least-violation flag (0/1), tracking residual, active flag per group, violation
        per group] (labels: DISTRIBUTION_LABELS)."""
        return np.array([self.max_violation, float(self.least_violation), self.tracking_residual,
                         *(float(self.active.get(g, False)) for g in GROUPS),
                         *(self.violation.get(g, 0.0) for g in GROUPS)])


def constraint_violation(C: np.ndarray, u: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Scaled violation of every row of C x ≤ u at x: (C_i x − u_i) / max(1, |u_i|, Σ_j |C_ij x_j|) (≤ 0 where
    the row holds) — a solver-independent measure of what a returned solution breaks, in units of the row's
    own magnitude (``kernels.row_violation_kernel``)."""
    return _row_stats(C, u, x, np.zeros(len(u), dtype=np.int64), 1, 0.0)[0]


def _row_stats(C, u, x, tag, n_groups: int, active_tol: float):
    """(violation per row, largest per group, any row active per group, group has rows) at x."""
    viol, worst = np.empty(len(u)), np.full(n_groups, -np.inf)
    active, present = np.zeros(n_groups, dtype=bool), np.zeros(n_groups, dtype=bool)
    row_violation_kernel(np.ascontiguousarray(C, dtype=float), np.ascontiguousarray(u, dtype=float),
                         np.ascontiguousarray(x, dtype=float), tag, float(active_tol), viol, worst, active, present)
    return viol, worst, active, present


def least_violation(H, g, C, u, x: np.ndarray) -> np.ndarray:
    """The solution of min ½xᵀHx + gᵀx subject to C x ≤ u that breaks the constraints least, for a QP with no
    feasible point: phase 1 finds the smallest scaled violations s* (min ½‖s‖² + 10⁻⁶ (½xᵀHx + gᵀx) subject
    to C_i x / σ_i − s_i ≤ u_i / σ_i, σ_i the rows' scales at ``x``); phase 2 minimizes the objective with
    every row relaxed by exactly that much."""
    n, mrows = x.size, len(u)
    sigma = np.maximum(1.0, np.maximum(np.abs(u), np.abs(C) @ np.abs(x)))
    Cs, us = C / sigma[:, None], u / sigma
    eps = 1e-6
    H1 = np.block([[eps * H, np.zeros((n, mrows))], [np.zeros((mrows, n)), np.eye(mrows)]])
    g1 = np.concatenate([eps * g, np.zeros(mrows)])
    C1 = np.hstack([Cs, -np.eye(mrows)])
    z = _solve(H1, g1, C1, us)[0]
    relaxed = u + sigma * np.maximum(z[n:], 0.0) * (1.0 + 1e-9) + 1e-12 * sigma
    return _solve(H, g, C, relaxed)[0]


def _solve(H, g, C, u) -> tuple[np.ndarray, str]:
    """min ½xᵀHx + gᵀx subject to C x ≤ u by daqp (a dense dual active-set solver): (x, exit flag name).

    An active-set method's answer is a function of (H, g, C, u) alone — the same floating-point operations in
    every process, no iteration count that depends on timing or threads — so the node graph gets the
    in-process numbers without a re-solve on top.  Nearly parallel rows (the stress rows of adjacent elements
    differ little) are handled by daqp's LDLᵀ updates of the active set, which add a row only while it keeps
    the factorization positive (a row nearly dependent on the active ones is not added twice); the primal
    tolerance (1e-10, rows ~1 in utilization units) keeps the returned point inside every row to well below the
    flagged violation VIOLATION_TOL."""
    m = len(u)
    if not m:
        return np.linalg.solve(H, -g), "SOLVED"
    x, _, flag, _ = daqp.solve(np.ascontiguousarray(H), np.ascontiguousarray(g), np.ascontiguousarray(C),
                               np.ascontiguousarray(u), np.full(m, -1e30), np.zeros(m, dtype=np.int32),
                               primal_tol=1e-10, iter_limit=MAX_ITER)
    return np.asarray(x), _DAQP_FLAGS.get(int(flag), f"flag {int(flag)}")


_DAQP_FLAGS = {1: "SOLVED", 2: "SOLVED (soft constraints violated)", -1: "PRIMAL INFEASIBLE", -2: "CYCLING",
               -3: "UNBOUNDED", -4: "ITERATION LIMIT", -5: "NONCONVEX", -6: "OVERDETERMINED INITIAL ACTIVE SET"}


@dataclass
class StressLimits:
    """The object's linearized stress at the current state: vm(G) ≈ vm + A (G − G_now) ≤ limit."""

    vm: np.ndarray              # (E,) von Mises stress now [Pa]
    A: np.ndarray               # (E, 6m) ∂vm/∂G [Pa per N, N m], world axes
    G_now: np.ndarray           # (6m,) the grasp wrenches vm belongs to
    limit: float                # [Pa], what the QP keeps (the material limit less any cushion)


GROUPS = ("normal", "friction", "grasp_force", "torque", "stress")   # the rows' tags: index in GROUPS
DISTRIBUTION_LABELS = ("max_violation", "least_violation", "tracking_residual", "active:" + ",".join(GROUPS),
                       "violation:" + ",".join(GROUPS))


def _f(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def distribute(A: np.ndarray, W_req: np.ndarray, G_nom: np.ndarray, robots: list[RobotLimits],
               grasp_force_limit: float | None, enabled: dict | None = None,
               stress: StressLimits | None = None, w_track: float = 1.0, w_int: float = 1e-4, G_prev: np.ndarray | None = None,
               w_smooth: float = 1e-2) -> Distribution:
    """Solve the distribution QP; ``enabled`` maps a group of GROUPS to False to drop it; ``G_prev`` (the last
    solution) adds w_smooth ‖G − G_prev‖², which keeps the distribution from chattering on active bounds (with
    w_smooth = 1e-3 its jumps as constraints switched in two_mm_beam_mixed excited the beam's bending
    vibration: von Mises transients 8 % above the quasi-static model; 1e-2 keeps them within 3 %)."""
    en = {g: True for g in GROUPS} if enabled is None else {g: enabled.get(g, True) for g in GROUPS}
    n = G_nom.size
    H = w_track * A.T @ A + w_int * np.eye(n)
    g = -w_track * A.T @ W_req - w_int * G_nom
    if G_prev is not None:
        H = H + w_smooth * np.eye(n)
        g = g - w_smooth * G_prev
    # the rows of every group, written in place into one C (the robots' rows touch only their own 6 columns)
    has_grasp = en["grasp_force"] and grasp_force_limit is not None
    n_stress = len(stress.vm) if en["stress"] and stress is not None else 0
    m = n_stress + sum(len(r.normal) * (en["normal"] + 4 * en["friction"]) + 8 * has_grasp
                       + 2 * int(np.isfinite(r.u_max).sum()) * en["torque"] for r in robots)
    C, u = np.zeros((m, n)), np.empty(m)
    tag = np.empty(m, dtype=np.int64)          # index into GROUPS of every row
    row = 0
    limit = float(grasp_force_limit) if has_grasp else math.nan
    for k, r in enumerate(robots):
        row = robot_rows_kernel(k, _f(r.D), _f(r.normal), _f(r.n_min), _f(r.T), _f(r.tangential), float(r.friction),
                                _f(r.u0), _f(r.U), _f(r.u_max), _f(r.W0), en["normal"], en["friction"], limit,
                                en["torque"], C, u, tag, row)
    if n_stress:
        A_u = stress.A / stress.limit           # in utilization units: rows scaled like the others' (~1)
        C[row:] = A_u
        u[row:] = 1.0 - stress.vm / stress.limit + A_u @ stress.G_now
        tag[row:] = GROUPS.index("stress")
    G, status = _solve(H, g, C, u)
    n_g = len(GROUPS)
    stats = _row_stats(C, u, G, tag, n_g, 1e-6 * max(1.0, abs(G).max()))
    least = bool(m) and stats[0].max() > VIOLATION_TOL
    if least:   # no solution within the constraints: command the one that breaks them least
        G = least_violation(H, g, C, u, G)
        stats = _row_stats(C, u, G, tag, n_g, 1e-6 * max(1.0, abs(G).max()))
    _, worst, any_active, present = stats     # per group: any row active, the largest violation
    active = {grp: bool(any_active[i]) for i, grp in enumerate(GROUPS)}
    violation = {grp: max(0.0, float(worst[i])) if present[i] else 0.0 for i, grp in enumerate(GROUPS)}
    return Distribution(G, status, float(np.linalg.norm(A @ G - W_req)), active, violation, least)
