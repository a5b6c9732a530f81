"""Scenario → a ready team simulation starting in static equilibrium.

1. The object is placed at its scenario pose (world), each robot at its initial platform pose.
2. Each arm is solved (inverse kinematics, platform held) to put its end effector on its grasp point with
   the grasp orientation; an unreachable grasp is a scenario error naming ``robots[i].grasp``.
3. The object's static problem is solved with the grasps held at those frames (FE Newton), which gives
   the deformed shape and every grasp's static wrench G_k.
4. Each robot's holding controller gets q_ref = its grasp configuration and the load compensation
   W_k = −G_k: at t = 0 robots and object are at rest in exact equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from mm_controller.low_level import ArmHold
from mm_dynamics.errors import ConfigError
from mm_dynamics.inverse_kinematics import UnreachableGrasp, solve_arm_ik
from mm_dynamics.model import build_mobile_manipulator
from mm_object_fem.config import load_object_spec
from mm_object_fem.dynamics import GeneralizedAlpha, GraspMotion
from mm_object_fem.model import build_object

from ..scenario import Scenario, Task, carry_task, formation_start, initial_state
from .coupled import TeamSimulation
from .object_side import ObjectSide
from .robot_side import RobotSide


def rpy_matrix(rpy) -> np.ndarray:
    """world ← frame rotation of roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll), URDF convention)."""
    return pin.rpy.rpyToMatrix(*[float(a) for a in rpy])


def smooth_step(t: float, start: float, duration: float) -> float:
    """Quintic 0 → 1 over [start, start + duration] with zero end velocity and acceleration."""
    s = min(max((t - start) / duration, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


class JointProfile:
    """q_ref(t) = q0 + smooth_step(t) (q1 − q0)."""

    def __init__(self, q0: np.ndarray, q1: np.ndarray, task: Task) -> None:
        self.q0, self.dq, self.task = q0, q1 - q0, task

    def __call__(self, t: float) -> np.ndarray:
        if self.task.kind == "hold":
            return self.q0
        return self.q0 + smooth_step(t, self.task.start, self.task.duration) * self.dq


STATIC_MOVE_FRACTION = 0.05   # the static start may move the object by at most this share of its size


def check_static_start(scenario: Scenario, obj, s0, G0: dict) -> None:
    """Refuse a static start no run should begin from (ConfigError naming the scenario and ``object.file``):

    - the equilibrium under gravity moves a node of the object by more than STATIC_MOVE_FRACTION of the
      object's largest dimension (a material meant in other units, e.g. ``young: 0.5`` for 0.5e9 Pa);
    - a node ends below the ground plane z = 0;
    - a grasp's static load exceeds the object's grasp-force limit, or any utilization (grasp force or von
      Mises, ``mm_object_fem.limits.utilization``) exceeds 1: the object cannot even be held."""
    from mm_object_fem.limits import utilization

    src, name = scenario.source, scenario.object.path.name
    x0 = obj.nodes0
    size = float((x0.max(axis=0) - x0.min(axis=0)).max())
    move = np.linalg.norm(s0.x - x0, axis=1)
    k = int(np.argmax(move))
    if move[k] > STATIC_MOVE_FRACTION * size:
        mat = obj.spec.material
        raise ConfigError(src, "object.file", f"{name}: the static start moves node {k} of the object by "
                          f"{move[k]:.4g} m under its weight, more than {100 * STATIC_MOVE_FRACTION:g} % of its "
                          f"largest dimension ({size:.3g} m): too soft for its grasps (material.young = "
                          f"{mat.young:.4g} Pa)")
    low = int(np.argmin(s0.x[:, 2]))
    if s0.x[low, 2] < 0.0:
        raise ConfigError(src, "object.pose", f"node {low} of {name} is {-s0.x[low, 2]:.4g} m below the ground "
                          "(z = 0) at the static start")
    limit = obj.spec.limits.grasp_force
    for g, w in G0.items():  # holding the object at all must respect its grasp-force limit
        if limit is not None and np.linalg.norm(w[:3]) > limit:
            raise ConfigError(src, "object.file",
                              f"the static load at grasp {g!r} ({np.linalg.norm(w[:3]):.1f} N) exceeds the "
                              f"object's grasp-force limit ({limit} N): limits and task contradict")
    util = utilization(obj, s0.x, s0.R, G0)
    if util.max_value > 1.0:
        raise ConfigError(src, "object.file", f"{name}: utilization {util.max_value:.3f} > 1 at the static start "
                          f"({util.max_where}): the object cannot be held as placed (limits.von_mises = "
                          f"{obj.spec.limits.von_mises} Pa)")


@dataclass
class StaticStart:
    """What every team starts from: the placed object, its integrator, the static state and grasp wrenches,
    and per robot (entry, model, grasp configuration q, η, lifted configuration, grasp orientation)."""

    scheme: str
    obj: object
    ga: GeneralizedAlpha
    s0: object
    G0: dict
    setups: list
    substeps: int
    control_every: int


def static_start(scenario: Scenario, scheme: str | None = None, *, lossless: bool = False,
                 object_tol: float | None = None) -> StaticStart:
    """Steps 1–3 of the module docstring and the start checks (``check_static_start``); ConfigError (file and
    key) for an unreachable grasp or lift, no static equilibrium, or a start no run should begin from.
    ``mm launch`` runs it once before starting any node."""
    scheme = scenario.coupling if scheme is None else scheme
    src = scenario.source
    oe = scenario.object
    ospec = load_object_spec(oe.path)
    if lossless:
        ospec = replace(ospec, material=replace(ospec.material, alpha=0.0, beta=0.0))
    obj = build_object(ospec, (rpy_matrix(oe.rpy), np.asarray(oe.xyz, float)))
    substeps = int(round(scenario.macro_step / scenario.physics_dt)) * scenario.substeps
    control_every = int(round(1.0 / (scenario.control_hz * scenario.macro_step)))
    setups = []
    for e in scenario.robots:
        mm = build_mobile_manipulator(e.spec)
        q, eta = initial_state(mm, e)
        p_grasp = obj.grasp_points[e.grasp.region]
        R_grasp = (rpy_matrix(e.grasp.rpy) if e.grasp.rpy is not None
                   else rpy_matrix((math.pi, 0.0, e.initial.yaw)))
        try:
            q = solve_arm_ik(mm, q, pin.SE3(R_grasp, p_grasp))
        except UnreachableGrasp as exc:
            raise ConfigError(src, f"robots[{e.index}].grasp", f"{e.name} cannot reach grasp "
                              f"{e.grasp.region!r} at {np.round(p_grasp, 4).tolist()} m: {exc}") from None
        q_lift = q
        if scenario.task.kind in ("lift", "carry"):
            try:  # the lifted grasp must be reachable from the start pose (a carry lifts before it drives)
                q_lift = solve_arm_ik(mm, q, pin.SE3(R_grasp, p_grasp + [0.0, 0.0, scenario.task.height]))
            except UnreachableGrasp as exc:
                key = "task.height" if scenario.task.kind == "lift" else "task.lift"
                raise ConfigError(src, key, f"{e.name} cannot lift grasp {e.grasp.region!r} by "
                                  f"{scenario.task.height} m: {exc}") from None
        setups.append((e, mm, q, eta, q_lift, R_grasp))
    regions = tuple(e.grasp.region for e in scenario.robots)
    tol = object_tol if object_tol is not None else (1e-10 if scheme == "monolithic" else 1e-7)
    ga = GeneralizedAlpha(obj, scenario.macro_step, grasped=regions, tol=tol)
    frames = {g: GraspMotion(obj.grasp_points[g], np.eye(3), *(np.zeros(3),) * 4) for g in regions}
    try:
        s0, G0 = ga.static_state(frames)
    except FloatingPointError as exc:
        raise ConfigError(src, "object.file", f"{oe.path.name}: no static start: {exc} (material and grasps "
                          "cannot hold the object)") from None
    check_static_start(scenario, obj, s0, G0)
    return StaticStart(scheme, obj, ga, s0, G0, setups, substeps, control_every)


def build_team(scenario: Scenario, scheme: str | None = None, *, lossless: bool = False,
               object_tol: float | None = None) -> TeamSimulation:
    """Team simulation of ``scenario`` (coupling ``scheme`` overrides the scenario's).

    lossless : drop the object's material damping, for energy checks (the controller gains and the
        integrator's ρ∞ stay as written: with ρ∞ = 1 and no damping at all, the stiff grasp-tie mode is only
        marginally stable under a load held over the step, so it is not offered).
    """
    st = static_start(scenario, scheme, lossless=lossless, object_tol=object_tol)
    scheme, obj, ga, s0, G0, setups = st.scheme, st.obj, st.ga, st.s0, st.G0, st.setups
    substeps, control_every = st.substeps, st.control_every
    if scenario.task.kind == "carry":
        return _carry_team(scenario, scheme, obj, ga, s0, G0, setups, substeps, control_every)
    robots = []
    for e, mm, q, eta, q_lift, _ in setups:
        qa = q[mm.seed_arm0:].copy()
        ctrl = ArmHold(mm, e.control.arm.kp, e.control.arm.kd, JointProfile(qa, q_lift[mm.seed_arm0:], scenario.task),
                       -G0[e.grasp.region])
        free = slice(mm.eta_arm0, mm.n_eta)  # braked platform: only the arm moves
        side_k = RobotSide(e.name, e.grasp.region, mm, q, eta, ctrl, free, scenario.macro_step, substeps,
                           control_every)
        side_k.load = -G0[e.grasp.region]  # the static load the robot holds at t = 0
        robots.append(side_k)
    side = ObjectSide(ga, s0, "cosim" if scheme == "monolithic" else scheme)
    return TeamSimulation(robots, side, scheme)


def _carry_team(scenario: Scenario, scheme: str, obj, ga, s0, G0, setups, substeps: int,
                control_every: int) -> TeamSimulation:
    """Free (unbraked) bases driven by the centralized augmented-object controller along the task's path."""
    from mm_controller.team_control import CarryController, DistributionSettings, RobotTaskFrame
    from mm_dynamics.dynamics import actuator_names, ee_motion
    from mm_dynamics.state import evaluated
    from mm_object_fem.grasp import condensed_at_grasps

    task = scenario.task
    R_o0, p_o0 = obj.pose
    regions = [e.grasp.region for e, *_ in setups]
    carry = carry_task(scenario)
    axles, F0 = formation_start(scenario)   # rear axle (car-like) / drive axle (differential) midpoints
    frames = []
    for e, mm, q, eta, _, _ in setups:
        fixed = [w for w in e.spec.wheels if w.kind == "fixed"]
        steered = [w for w in e.spec.wheels if w.kind == "steered"]
        ax = float(np.mean([w.position[0] for w in fixed]))
        ee = ee_motion(mm, evaluated(mm, q, eta))
        wheelbase = float(np.mean([w.position[0] for w in steered])) - ax if steered else 0.0
        frames.append((e, mm, q, ax, wheelbase, ee))
    RF0T = rpy_matrix((0.0, 0.0, F0[2])).T
    robots_cfg, p_ref, R_ref = [], [], []
    for (e, mm, q, ax, wheelbase, ee), axle in zip(frames, axles):
        u_max = np.full(len(actuator_names(mm)), np.inf)
        u_max[len(u_max) - mm.n_arm:] = mm.torque_limits_arm
        wheels = {w.name: w for w in e.spec.wheels}
        wheel_y = () if wheelbase else tuple(float(wheels[next(iter(m))].position[1]) for m in e.spec.platform.mobility)
        robots_cfg.append(RobotTaskFrame(mm, R_o0.T @ (ee.p - p_o0), R_o0.T @ ee.R,
                                         (RF0T @ np.array([*(axle - F0[:2]), 0.0]))[:2], ax, wheelbase,
                                         q[mm.seed_arm0:].copy(), wheel_y, u_max))
        p_ref.append(ee.p)
        R_ref.append(ee.R)
    cond = condensed_at_grasps(obj)
    order = np.concatenate([np.arange(6 * cond.names.index(g), 6 * cond.names.index(g) + 6) for g in regions])
    M0, C0, K0 = (X[np.ix_(order, order)] for X in (cond.M0, cond.C0, cond.K0))
    f_g = np.column_stack([np.asarray(cond.Psi.T @ obj.gravity_force(e)).ravel()[order] for e in np.eye(3)])
    dist = DistributionSettings(n_min_fraction=scenario.n_min_fraction, grasp_force_limit=obj.spec.limits.grasp_force,
                                internal_force=task.internal_force, enabled=dict(task.constraints))
    stress = None
    if obj.spec.limits.von_mises is not None:
        from mm_object_fem.limits import StressSensitivity
        stress = StressSensitivity(obj, cond, regions, s0.x, s0.R, np.concatenate([G0[g] for g in regions]))
    ctrl = CarryController(robots_cfg, (M0, C0, K0), f_g, np.array(p_ref), np.array(R_ref), carry,
                           distribution=dist, stress=stress)
    robots = []
    for e, mm, q, eta, _, _ in setups:
        side_k = RobotSide(e.name, e.grasp.region, mm, q, eta, None, None, scenario.macro_step, substeps,
                           control_every)
        side_k.load = -G0[e.grasp.region]
        robots.append(side_k)
    side = ObjectSide(ga, s0, "cosim" if scheme == "monolithic" else scheme)
    team = TeamSimulation(robots, side, scheme, controller=ctrl)
    team.task = carry
    return team
