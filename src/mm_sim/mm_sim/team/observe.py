"""What is reported about the object at a sample instant: its utilization, its pose in ``world``, the task's
pose and the tracking error — the in-process run and the graph's object_sim alike."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mm_object_fem.limits import Utilization, utilization
from mm_object_fem.model import object_pose

from ..scenario import Scenario
from .assembly import smooth_step


def desired_object_pose(scenario: Scenario, carry, p0: np.ndarray, R0: np.ndarray,
                        t: float) -> tuple[np.ndarray, np.ndarray]:
    """The task's object pose at t in ``world`` (position [m]; rotation world ← object frame): hold/lift from
    the start pose (p0, R0), carry from the controller's task ``carry``."""
    task = scenario.task
    if carry is not None:  # the carry task's object frame
        m = carry.object_motion(t)
        return m.p, m.R
    if task.kind == "lift":
        return p0 + np.array([0.0, 0.0, task.height * smooth_step(t, task.start, task.duration)]), R0
    return p0, R0


def tracking_error(p, R, pd, Rd) -> tuple[float, float]:
    """(position error [m], orientation error [rad]) of the object pose (p, R) against (pd, Rd)."""
    return (float(np.linalg.norm(p - pd)),
            float(np.arccos(np.clip(0.5 * (np.trace(Rd.T @ R) - 1.0), -1.0, 1.0))))


def object_world_pose(obj, x: np.ndarray, R_nodes: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The deformed object's frame in ``world``: its mass center [m] and orientation world ← object frame —
    the best-fit rotation of the deformation (``object_pose``, relative to the placed reference) composed
    with the rotation of the object's placement."""
    p, R_fit = object_pose(obj, x, R_nodes)
    return p, R_fit @ obj.pose[0]


@dataclass
class ObjectSample:
    """One sample: sim time t [s], utilization, pose (p [m], R world ← object), the task's (pd, Rd), the
    tracking error (position [m], orientation [rad])."""

    t: float
    util: Utilization
    p: np.ndarray
    R: np.ndarray
    pd: np.ndarray
    Rd: np.ndarray
    error: tuple[float, float]


class ObjectObserver:
    """Samples of the object side ``side`` (``ObjectSide``) for ``scenario``; ``carry``: the controller's
    CarryTask (None for hold / lift: their desired pose starts at the first sample's).  Keeps the worst
    utilization and tracking errors seen."""

    def __init__(self, scenario: Scenario, side, carry=None) -> None:
        self.scenario, self.side, self.carry = scenario, side, carry
        self.start: tuple[np.ndarray, np.ndarray] | None = None
        self.worst = {"utilization": 0.0, "position_error_m": 0.0, "orientation_error_rad": 0.0}

    def sample(self, t: float) -> ObjectSample:
        side = self.side
        s, obj = side.state, side.integrator.obj
        util = utilization(obj, s.x, s.R, {g: w for g, w in zip(side.grasps, side.wrenches)})
        p, R = object_world_pose(obj, s.x, s.R)
        if self.start is None:
            self.start = (p, R)
        pd, Rd = desired_object_pose(self.scenario, self.carry, *self.start, t)
        err = tracking_error(p, R, pd, Rd)
        w = self.worst
        w["utilization"] = max(w["utilization"], util.max_value)
        w["position_error_m"] = max(w["position_error_m"], err[0])
        w["orientation_error_rad"] = max(w["orientation_error_rad"], err[1])
        return ObjectSample(t, util, p, R, pd, Rd, err)
