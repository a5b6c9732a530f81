"""A run's start-up (``startup.build_startup``) → its parts, each built on its own.

Every part of a team run is built from the same :class:`~mm_sim.team.startup.Startup` — the in-process
team builds all of them, a node of the graph only its own: a robot (:func:`robot_side`), the object
(:func:`object_side`), the carry controller (:func:`carry_controller`), the stability monitor
(:func:`stability_monitor`).  At t = 0 robots and object are at rest in exact equilibrium: each robot at its
grasp configuration holding W_k = −G_k, the object in its static state.
"""

from __future__ import annotations

import numpy as np

from ..scenario import Scenario, Task
from .startup import Startup, build_object_model, build_startup, object_integrator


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


def hold_controller(scenario: Scenario, entry, mm, q: np.ndarray, q_lift: np.ndarray, load: np.ndarray):
    """A hold / lift robot's own controller: braked platform, arm PD along the lift profile with the static
    load ``load`` (the object's wrench on the end effector) compensated (``mm_controller.low_level.ArmHold``)."""
    from mm_controller.low_level import ArmHold

    a0 = mm.seed_arm0
    return ArmHold(mm, entry.control.arm.kp, entry.control.arm.kd, JointProfile(q[a0:].copy(), q_lift[a0:],
                                                                                scenario.task), load)


def robot_model(startup: Startup, name: str):
    """The robot's MobileManipulator (its URDF arm on its base, from the robot file)."""
    from mm_dynamics.model import build_mobile_manipulator

    return build_mobile_manipulator(_entry(startup.scenario, name).spec)


def _entry(scenario: Scenario, name: str):
    return next(e for e in scenario.robots if e.name == name)


def robot_side(startup: Startup, name: str, mm=None):
    """Robot ``name`` at its start: a carry's robots take their efforts from the team controller, a hold /
    lift robot brakes its platform and runs its own arm controller."""
    from .robot_side import RobotSide

    sc, rs = startup.scenario, startup.robot(name)
    e = _entry(sc, name)
    mm = robot_model(startup, name) if mm is None else mm
    if sc.task.kind == "carry":
        ctrl, free = None, None
    else:
        ctrl, free = hold_controller(sc, e, mm, rs.q, rs.q_lift, -rs.G0), slice(mm.eta_arm0, mm.n_eta)
    side = RobotSide(name, rs.grasp, mm, rs.q, rs.eta, ctrl, free, sc.macro_step, startup.substeps,
                     startup.control_every)
    side.load = -rs.G0   # the static load the robot holds at t = 0
    return side


def object_side(startup: Startup, obj=None):
    """The FE object in its static state with a fresh integrator (``cosim`` exchange, or ``bare``)."""
    from .object_side import ObjectSide

    obj = build_object_model(startup.scenario, startup.lossless) if obj is None else obj
    scheme = "cosim" if startup.scheme == "monolithic" else startup.scheme
    return ObjectSide(object_integrator(startup, obj), startup.s0, scheme)


def carry_controller(startup: Startup, models: list | None = None, obj=None):
    """The centralized augmented-object controller of a carry task (``models``: the robots' MobileManipulators
    in robot order; built when not given); N_min of every robot from the start-up."""
    from mm_controller.team_control import CarryController, DistributionSettings, RobotTaskFrame

    from ..scenario import carry_task

    sc = startup.scenario
    models = [robot_model(startup, r.name) for r in startup.robots] if models is None else models
    frames = [RobotTaskFrame(mm, r.frame["r_grasp"], r.frame["R_grasp"], r.frame["axle_in_F"], r.frame["axle_in_v"],
                             r.frame["wheelbase"], r.frame["q_arm0"], r.frame["wheel_y"], r.frame["u_max"],
                             n_min=r.n_min, n_floor=r.n_floor) for mm, r in zip(models, startup.robots)]
    c = startup.carry
    stress = None
    if startup.stress is not None:
        from mm_object_fem.limits import StressSensitivity

        obj = build_object_model(sc, startup.lossless) if obj is None else obj
        stress = StressSensitivity(obj, **startup.stress)
    task = sc.task
    spec_limit = _grasp_force_limit(sc, obj)
    dist = DistributionSettings(n_min_fraction=sc.n_min_fraction, grasp_force_limit=spec_limit,
                                internal_force=task.internal_force, enabled=dict(task.constraints))
    return CarryController(frames, (c["M0"], c["C0"], c["K0"]), c["f_g"], np.array([r.p_ref for r in startup.robots]),
                           np.array([r.R_ref for r in startup.robots]), carry_task(sc), distribution=dist,
                           stress=stress)


def _grasp_force_limit(sc: Scenario, obj) -> float | None:
    if obj is not None:
        return obj.spec.limits.grasp_force
    from mm_object_fem.config import load_object_spec

    return load_object_spec(sc.object.path).limits.grasp_force


def stability_monitor(startup: Startup, models: list | None = None):
    """The margins monitor of the team with the start-up's static reports (levels, N_min)."""
    from mm_controller.stability import Thresholds

    from .monitor import StabilityMonitor

    sc = startup.scenario
    models = [robot_model(startup, r.name) for r in startup.robots] if models is None else models
    return StabilityMonitor([r.name for r in startup.robots], models, [r.static for r in startup.robots],
                            Thresholds(sc.warn_fraction, sc.n_min_fraction), braked=sc.task.kind != "carry")


def team_from_startup(startup: Startup):
    """The whole team in one process (``mm sim``): every part of the start-up."""
    from .coupled import TeamSimulation

    robots = [robot_side(startup, r.name) for r in startup.robots]
    obj = build_object_model(startup.scenario, startup.lossless)
    side = object_side(startup, obj)
    ctrl = None
    if startup.scenario.task.kind == "carry":
        ctrl = carry_controller(startup, [r.mm for r in robots], obj)
    team = TeamSimulation(robots, side, startup.scheme, controller=ctrl)
    team.task = ctrl.task if ctrl is not None else None
    return team


def build_team(scenario: Scenario, scheme: str | None = None, *, lossless: bool = False,
               object_tol: float | None = None):
    """Team simulation of ``scenario`` (coupling ``scheme`` overrides the scenario's).

    lossless : drop the object's material damping, for energy checks (the controller gains and the
        integrator's ρ∞ stay as written: with ρ∞ = 1 and no damping at all, the stiff grasp-tie mode is only
        marginally stable under a load held over the step, so it is not offered).
    """
    return team_from_startup(build_startup(scenario, scheme, lossless=lossless, object_tol=object_tol))
