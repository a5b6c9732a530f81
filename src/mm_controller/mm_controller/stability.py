"""Stability margins of one mobile manipulator (Tanner 2001 §5; definitions in the module docstring and the README).

From the state (q, η, η̇), the actuator efforts and the end-effector load W (world axes, at the ee point):

- wheel ground reactions (``mm_dynamics.dynamics.wheel_ground_reactions``: tangential parts from the rolling
  constraints, normals from the whole robot's momentum balance; least-norm where indeterminate);
- the minimum normal force and its margin above N_min (default 10 % of each wheel's static load);
- friction utilization max_j |F_t,j| / (η F_n,j) (> 1: the wheel skids; seed §5 with the √(1+η²) erratum,
  written plainly |F_t| ≤ η F_n);
- the force-angle stability measure of Papadopoulos & Rey (1996) with its moment term,
  α = min_i θ_i ‖f_r‖ [N rad], θ_i > 0 while the net force line passes inside tip-over axis i;
- the zero-moment point on the flat ground and its signed distance to the support polygon [m] (> 0 inside).

f_r, n_r are the net force and moment on the robot other than the ground reactions (gravity, minus the rate
of change of momentum, the end-effector load), taken at the whole robot's mass center p_c:
f_r = m g + W_f − ḣ_lin,  n_r = (p_ee − p_c) × W_f + W_m − ḣ_ang (Pinocchio's centroidal momentum).
With three wheels the normal forces are statically determinate, and a normal force, the force-angle measure
and the ZMP margin all reach zero at the same instant (tested by a load sweep).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mm_dynamics.geometry import cross3
from mm_dynamics.dynamics import GroundReactions, wheel_ground_reactions
from mm_dynamics.model import MobileManipulator
from mm_dynamics.state import RobotData

from .kernels import force_angle_kernel, polygon_margin_kernel, support_polygon_kernel, tipover_measures_kernel


OK, WARN, ERROR = 0, 1, 2


def support_polygon(points: np.ndarray) -> np.ndarray:
    """Indices of the contact points on their convex hull in the ground plane, counterclockwise from above."""
    return support_polygon_kernel(np.ascontiguousarray(points, dtype=float))


def force_angle_measure(contacts: np.ndarray, p_c: np.ndarray, f_r: np.ndarray, n_r: np.ndarray
                        ) -> tuple[float, np.ndarray]:
    """Papadopoulos–Rey force-angle measure α = min_i θ_i ‖f_r‖ [N rad] and the angles θ_i [rad].

    contacts : (n, 3) ground-contact points in support-polygon order (counterclockwise from above).
    Tip-over axis i runs along â_i = (p_{i+1} − p_i)/‖·‖; l_i = (I − â_iâ_iᵀ)(p_{i+1} − p_c) is the axis
    normal through p_c; the moment about the axis, n_i = â_iâ_iᵀ n_r, is replaced by the couple
    f_i* = (I − â_iâ_iᵀ) f_r + (l̂_i × n_i)/‖l_i‖; θ_i is the angle from l_i to f_i*, positive when f_i*
    turns from l_i towards the inside of the polygon ((l̂_i × f̂_i*)·â_i > 0).  (``kernels.force_angle_kernel``)
    """
    theta = np.empty(len(contacts))
    alpha = force_angle_kernel(np.ascontiguousarray(contacts, dtype=float), np.ascontiguousarray(p_c, dtype=float),
                               np.ascontiguousarray(f_r, dtype=float), np.ascontiguousarray(n_r, dtype=float), theta)
    return alpha, theta


def polygon_margin(polygon_xy: np.ndarray, p_xy: np.ndarray) -> float:
    """Signed distance [m] from p to the nearest edge of a counterclockwise convex polygon (> 0 inside)."""
    return polygon_margin_kernel(np.ascontiguousarray(polygon_xy, dtype=float), float(p_xy[0]), float(p_xy[1]))


@dataclass
class StabilityReport:
    """Margins of one robot at one instant (units in the field comments)."""

    normal: np.ndarray              # (w,) wheel normal forces [N], wheel order of the robot file
    tangential: np.ndarray          # (w,) horizontal ground-force magnitudes [N]
    friction_utilization: float     # max_j |F_t| / (η F_n) [-] (inf when a wheel is unloaded)
    min_normal: float               # [N]
    normal_margin: float            # min_j (F_n,j − N_min,j) [N]
    force_angle: float              # α [N rad]
    zmp: np.ndarray                 # (3,) [m], world
    zmp_margin: float               # signed distance to the support polygon [m]
    level: int = OK                 # OK / WARN / ERROR
    messages: list[str] = field(default_factory=list)

    def vector(self) -> np.ndarray:
        """Layout of /mmK/stability (std_msgs/Float64MultiArray): [level, min normal force, normal margin,
        friction utilization, force-angle measure, ZMP margin, ZMP x, ZMP y, normal force of every wheel]."""
        return np.concatenate([[self.level, self.min_normal, self.normal_margin, self.friction_utilization,
                                self.force_angle, self.zmp_margin, self.zmp[0], self.zmp[1]], self.normal])


VECTOR_LABELS = ("level", "min_normal_force", "normal_margin", "friction_utilization", "force_angle",
                 "zmp_margin", "zmp_x", "zmp_y")


@dataclass(frozen=True)
class Thresholds:
    """WARN when a margin falls below ``warn_fraction`` of its static value (ERROR at zero: tipping, a
    non-positive force-angle measure or ZMP margin, or friction utilization ≥ 1)."""

    warn_fraction: float = 0.25
    n_min_fraction: float = 0.10     # N_min = this fraction of each wheel's static load


def stability_margins(mm: MobileManipulator, data: RobotData, eta_dot: np.ndarray, u: np.ndarray,
                      ee_wrench: np.ndarray | None = None, static: "StabilityReport | None" = None,
                      thresholds: Thresholds = Thresholds(), braked: bool = False) -> StabilityReport:
    """All margins of one robot at data's state (``mm_dynamics.state.evaluate``, full level) with reduced
    accelerations η̇, efforts u and end-effector load W; ``static`` (the report at the static start) sets N_min and the
    WARN levels (without it N_min = 0 and only ERROR is judged).  ``braked``: the wheels are locked, so the
    longitudinal forces are brake reactions (found with the lateral ones from the platform's balance)."""
    gr = wheel_ground_reactions(mm, data, eta_dot, u, ee_wrench, braked=braked)
    tang = np.hypot(gr.longitudinal, gr.lateral)
    normal = gr.normal
    eta_f = mm.spec.platform.friction
    fu = max((t / (eta_f * n) if n > 0.0 else math.inf) for t, n in zip(tang.tolist(), normal.tolist()))
    W = np.zeros(6) if ee_wrench is None else np.asarray(ee_wrench, float)
    c = gr.com  # f_r, n_r from the momentum rate the ground reactions were solved with (same quantities)
    f_r = mm.mass * mm.model.gravity.linear + W[:3] - gr.momentum_rate[:3]
    n_r = W[3:] + cross3(gr.ee_point - c, W[:3]) - gr.momentum_rate[3:]
    meas = np.empty(4)
    tipover_measures_kernel(gr.contact_points, c, f_r, n_r, meas)
    alpha, z, zm = float(meas[0]), np.array([meas[1], meas[2], 0.0]), float(meas[3])
    n_min = np.zeros_like(normal) if static is None else thresholds.n_min_fraction * static.normal
    rep = StabilityReport(normal, tang, fu, float(normal.min()), float((normal - n_min).min()), alpha, z, zm)
    names = [w.spec.name for w in mm.wheels]
    if normal.min() <= 0.0:
        rep.level = ERROR
        rep.messages.append(f"tipping: wheel {names[int(np.argmin(normal))]} normal force {normal.min():.1f} N <= 0")
    if alpha <= 0.0 or zm <= 0.0:
        rep.level = ERROR
        rep.messages.append(f"force-angle measure {alpha:.2f} N rad, ZMP margin {zm:.3f} m")
    if rep.friction_utilization >= 1.0:
        rep.level = ERROR
        rep.messages.append(f"skid: friction utilization {rep.friction_utilization:.2f}")
    if static is not None and rep.level == OK:
        w = thresholds.warn_fraction
        low = [name for name, val, ref in (("normal margin", rep.normal_margin, static.normal_margin),
                                           ("force-angle measure", alpha, static.force_angle),
                                           ("ZMP margin", zm, static.zmp_margin)) if val < w * ref]
        if rep.normal_margin <= 0.0:
            low.append(f"normal force below N_min ({rep.min_normal:.1f} N)")
        if low:
            rep.level = WARN
            rep.messages.append("low " + ", ".join(low))
    return rep


def normal_force_sensitivity(gr: GroundReactions) -> np.ndarray:
    """D (w, 6) = ∂F_n/∂W: how the wheel normal forces of the ground reactions ``gr`` change with the
    end-effector load W (world axes at the ee point) at fixed motion.  From ΣF_z and the horizontal moments
    about the ground point O under the mass center (ground tangential forces have no horizontal moment about O):
    the normals' least-norm map from [F_z, M_x, M_y] (``gr.normal_map``, the margins' own) times the load's
    share of them."""
    c = gr.com
    r = gr.ee_point - np.array([c[0], c[1], 0.0])
    E = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                  [0.0, -r[2], r[1], 1.0, 0.0, 0.0],
                  [r[2], 0.0, -r[0], 0.0, 1.0, 0.0]])
    return -gr.normal_map @ E  # need = ḣ − known(W): the load enters with a minus sign
