"""In-process run of a team scenario (robots + object): step the team, sample at ``publish_hz``, record.

Topics (all stamped with sim time; frames: README "Frames and coordinates"):
/mmK/odom (nav_msgs/Odometry), /mmK/joint_states (sensor_msgs/JointState),
/mmK/grasp_wrench (geometry_msgs/WrenchStamped: the wrench of the object on the end effector, world axes,
at the grasp point), /object/pose (geometry_msgs/PoseStamped), /object/nodes (geometry_msgs/PoseArray),
/object/utilization (std_msgs/Float64MultiArray, layout in conversions.msg_from_utilization),
/object/markers (visualization_msgs/MarkerArray), /object/desired_pose (geometry_msgs/PoseStamped: the task's
object pose), /object/tracking_error (std_msgs/Float64MultiArray: [position error m, orientation error rad]),
/mmK/stability (std_msgs/Float64MultiArray, layout in mm_controller.stability.StabilityReport.vector) and
/diagnostics (diagnostic_msgs/DiagnosticArray, one status per robot).  Stability margins are evaluated at
every control step; the messages carry the latest at the publish rate; every change of level is an event.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mm_object_fem.limits import utilization
from mm_object_fem.meshes import boundary_faces
from mm_object_fem.model import object_pose

from mm_controller.stability import VECTOR_LABELS, StabilityReport, Thresholds, stability_margins

from mm_controller.force_distribution import DISTRIBUTION_LABELS

from .conversions import (DIAGNOSTIC_ARRAY, FLOAT64_MULTI_ARRAY, JOINT_STATE, MARKER_ARRAY, ODOMETRY, POSE_ARRAY,
                          POSE_STAMPED, WRENCH_STAMPED, msg_from_diagnostics, msg_from_distribution,
                          msg_from_joint_state, msg_from_nodes, msg_from_object_markers, msg_from_odometry,
                          msg_from_pose, msg_from_stability, msg_from_utilization, msg_from_wrench)
from .health import LEVELS, RunHealth
from .runner import joint_state_arrays
from .scenario import Scenario, run_description
from .team.assembly import build_team, smooth_step
from .team.coupled import TeamSimulation

RECOVERY = 20  # control steps a lower level must hold before it is reported


@dataclass
class TeamResult:
    """Sampled history of a team run (one row per publish instant)."""

    scenario: Scenario
    team: TeamSimulation
    duration: float
    wall_time: float
    bag: Path | None
    t: list = field(default_factory=list)
    loads: list = field(default_factory=list)          # (m, 6) wrench of the object on each end effector
    object_pose: list = field(default_factory=list)    # (p (3,), R (3,3)): mass center, world ← object frame
    utilization: list = field(default_factory=list)    # max utilization
    energy_balance: list = field(default_factory=list)  # E(t) − E(0) − W_actuators(t) [J]
    tracking_error: list = field(default_factory=list)  # (position [m], orientation [rad]) vs the task
    stability: list = field(default_factory=list)      # per publish instant: [StabilityReport per robot]
    min_margins: dict = field(default_factory=dict)    # robot -> (min normal [N], min force angle, min ZMP margin)
    events: list = field(default_factory=list)         # "t=… s mmK: LEVEL: message"
    health: RunHealth | None = None                    # what was flagged (utilization, QP, task)


DISTRIBUTION_TOPIC = "/controller/distribution"


def topic_types(robot_names: list[str], controller: bool = False) -> list[tuple[str, str]]:
    """(topic, type) of every recorded topic of a team run (the in-process run and the node graph alike);
    ``controller``: a carry task's, with /controller/distribution."""
    out = [(DISTRIBUTION_TOPIC, FLOAT64_MULTI_ARRAY)] if controller else []
    for name in robot_names:
        out += [(f"/{name}/odom", ODOMETRY), (f"/{name}/joint_states", JOINT_STATE),
                (f"/{name}/grasp_wrench", WRENCH_STAMPED), (f"/{name}/stability", FLOAT64_MULTI_ARRAY)]
    return out + [("/object/pose", POSE_STAMPED), ("/object/nodes", POSE_ARRAY),
                  ("/object/utilization", FLOAT64_MULTI_ARRAY), ("/object/markers", MARKER_ARRAY),
                  ("/object/desired_pose", POSE_STAMPED), ("/object/tracking_error", FLOAT64_MULTI_ARRAY),
                  ("/diagnostics", DIAGNOSTIC_ARRAY)]


def _topics(writer, team: TeamSimulation) -> None:
    for topic, kind in topic_types([r.name for r in team.robots], team.controller is not None):
        writer.add_topic(topic, kind)


class Monitor:
    """Stability margins of every robot at every control step, levels against the static start, events."""

    def __init__(self, team: TeamSimulation, thresholds: Thresholds) -> None:
        self.team, self.thresholds = team, thresholds
        self.static = [self._report(r, None) for r in team.robots]
        self.latest = list(self.static)
        self.levels = [rep.level for rep in self.static]
        self.kinds = [set() for _ in self.static]
        self.below = [0 for _ in self.static]
        self.min = {r.name: [np.inf, np.inf, np.inf] for r in team.robots}
        self.events: list[str] = []
        self.update()

    def _report(self, r, static: StabilityReport | None) -> StabilityReport:
        return stability_margins(r.mm, r.data, r.eta_dot, r.u, r.load, static=static,
                                 thresholds=self.thresholds, braked=r.free is not None)

    def update(self) -> None:
        for k, r in enumerate(self.team.robots):
            rep = self._report(r, self.static[k])
            self.latest[k] = rep
            m = self.min[r.name]
            m[0], m[1], m[2] = min(m[0], rep.min_normal), min(m[1], rep.force_angle), min(m[2], rep.zmp_margin)
            kind = lambda msg: msg.split(":")[0].split(" ")[0]  # noqa: E731 — tipping, skid, force-angle, low
            kinds = {kind(msg) for msg in rep.messages}
            fresh = [msg for msg in rep.messages if kind(msg) not in self.kinds[k]]
            # events: a rise of the level or a new kind of condition at once; a recovery once it has held
            # for RECOVERY control steps (a margin hovering at its threshold does not flood the log)
            self.below[k] = self.below[k] + 1 if rep.level < self.levels[k] else 0
            if rep.level > self.levels[k] or fresh or self.below[k] >= RECOVERY:
                self.events.append(f"t={self.team.t:.3f} s {r.name}: {LEVELS[rep.level]}: "
                                   f"{'; '.join(fresh or rep.messages) or 'margins back above their thresholds'}")
                self.levels[k] = rep.level
                self.below[k] = 0
                self.kinds[k] = set()
            self.kinds[k] |= kinds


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


def robot_messages(r, t_ns: int) -> list[tuple[str, dict]]:
    """/mmK/odom, /mmK/joint_states and /mmK/grasp_wrench of robot side ``r`` at its current state."""
    mm = r.mm
    names, pos, vel, eff, v = joint_state_arrays(mm, r.data, r.u)
    return [(f"/{r.name}/odom", msg_from_odometry(r.name, t_ns, r.q, v[:3], mm.spec.platform.com_height)),
            (f"/{r.name}/joint_states", msg_from_joint_state(t_ns, names, pos, vel, eff)),
            (f"/{r.name}/grasp_wrench", msg_from_wrench(t_ns, r.load))]


def stability_messages(robots, reports, t_ns: int, health: dict | None = None) -> list[tuple[str, dict]]:
    """/mmK/stability of every robot and one /diagnostics array with a status per robot and the run's
    ``object/health`` status (``health.RunHealth.status``)."""
    out, statuses = [], []
    for r, rep in zip(robots, reports):
        wheels = [wi.spec.name for wi in r.mm.wheels]
        out.append((f"/{r.name}/stability", msg_from_stability(rep.vector(), VECTOR_LABELS, wheels)))
        values = {"min_normal_force_N": f"{rep.min_normal:.3f}", "normal_margin_N": f"{rep.normal_margin:.3f}",
                  "friction_utilization": f"{rep.friction_utilization:.4f}",
                  "force_angle_N_rad": f"{rep.force_angle:.3f}", "zmp_margin_m": f"{rep.zmp_margin:.4f}"}
        statuses.append({"level": rep.level, "name": f"{r.name}/stability", "hardware_id": r.name,
                         "message": "; ".join(rep.messages) or "margins OK", "values": values})
    if health is not None:
        statuses.append(health)
    return out + [("/diagnostics", msg_from_diagnostics(t_ns, statuses))]


def object_messages(side, util, pose, desired, err, faces, width: float, t_ns: int) -> list[tuple[str, dict]]:
    """The /object/* topics of object side ``side`` at its current state."""
    s, obj = side.state, side.integrator.obj
    (p, R), (pd, Rd) = pose, desired
    return [("/object/desired_pose", msg_from_pose(t_ns, pd, Rd)),
            ("/object/tracking_error", {"layout": {"dim": [{"label": "position_m,orientation_rad",
                                                             "size": 2, "stride": 2}]}, "data": list(err)}),
            ("/object/pose", msg_from_pose(t_ns, p, R)),
            ("/object/nodes", msg_from_nodes(t_ns, s.x, s.R)),
            ("/object/utilization", msg_from_utilization(util.max_value, util.grasps, util.elements)),
            ("/object/markers", msg_from_object_markers(t_ns, obj.kind, s.x, obj.cells, faces, util.elements,
                                                        [s.frames[g].p for g in side.grasps], width))]


def marker_geometry(obj) -> tuple[np.ndarray | None, float]:
    """(boundary faces of a tet mesh, drawn width of a beam [m]) for /object/markers."""
    faces = boundary_faces(obj.cells) if obj.kind == "tet" else None
    width = float(obj.spec.mesh.params.get("width", 2 * obj.spec.mesh.params.get("radius", 0.025))) \
        if obj.kind == "beam" else 0.0
    return faces, width


def object_world_pose(obj, x: np.ndarray, R_nodes: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The deformed object's frame in ``world``: its mass center [m] and orientation world ← object frame —
    the best-fit rotation of the deformation (``object_pose``, relative to the placed reference) composed
    with the rotation of the object's placement."""
    p, R_fit = object_pose(obj, x, R_nodes)
    return p, R_fit @ obj.pose[0]


def object_sample(side):
    """(utilization, (p, R) in world) of the object side now."""
    s, obj = side.state, side.integrator.obj
    return (utilization(obj, s.x, s.R, {g: w for g, w in zip(side.grasps, side.wrenches)}),
            object_world_pose(obj, s.x, s.R))


def run_team(scenario: Scenario, duration: float | None = None, record: Path | None = None,
             scheme: str | None = None) -> TeamResult:
    """Run a team scenario in-process for ``duration`` [s] (default: the scenario's)."""
    duration = scenario.duration if duration is None else duration
    team = build_team(scenario, scheme)
    n_steps = int(round(duration / scenario.macro_step))
    every = int(round(1.0 / (scenario.publish_hz * scenario.macro_step)))
    obj = team.object.integrator.obj
    faces, width = marker_geometry(obj)
    writer = None
    if record is not None:
        from .bag import BagWriter
        writer = BagWriter(Path(record), custom_data=run_description(scenario))
        _topics(writer, team)
    E0 = team.energy()
    res = TeamResult(scenario, team, duration, 0.0, Path(record) if record is not None else None)
    res.health = RunHealth(scenario, team.task)
    control_every = team.robots[0].control_every
    start = time.perf_counter()
    monitor = Monitor(team, Thresholds(scenario.warn_fraction, scenario.n_min_fraction))
    ctrl = team.controller
    try:
        for k in range(n_steps + 1):
            if k % control_every == 0 and k > 0:
                monitor.update()
            if k % every == 0:
                _sample(res, team, writer, E0, faces, width, monitor, last=k == n_steps)
            if k < n_steps:
                team.step()
                sol = ctrl.last_distribution if ctrl is not None and k % control_every == 0 else None
                if sol is not None:
                    res.health.distribution(k * scenario.macro_step, sol.least_violation, sol.violation)
                    if writer is not None:
                        writer.write(DISTRIBUTION_TOPIC, msg_from_distribution(k, sol.vector(), DISTRIBUTION_LABELS),
                                     int(round(k * scenario.macro_step * 1e9)))
        if n_steps % every:   # the last step is no publish instant: the task is judged at the last sample
            res.health.finish(team.t, res.tracking_error[-1])
    finally:
        if writer is not None:
            writer.close()
    res.wall_time = time.perf_counter() - start
    res.min_margins = {k: tuple(v) for k, v in monitor.min.items()}
    res.events = monitor.events
    return res


def _sample(res: TeamResult, team: TeamSimulation, writer, E0: float, faces, width: float, monitor,
            last: bool = False) -> None:
    t = team.t
    t_ns = int(round(t * 1e9))
    side = team.object
    util, (p, R) = object_sample(side)
    res.t.append(t)
    res.loads.append(np.array([r.load for r in team.robots]))
    res.object_pose.append((p, R))
    res.utilization.append(util.max_value)
    res.energy_balance.append(team.energy() - E0 - team.actuator_work())
    p0, R0 = res.object_pose[0]
    pd, Rd = desired_object_pose(res.scenario, team.task, p0, R0, t)
    err = tracking_error(p, R, pd, Rd)
    res.tracking_error.append(err)
    res.stability.append(list(monitor.latest))
    res.health.utilization(t, util.max_value, util.grasps, util.elements)
    if last:
        res.health.finish(t, err)
    if writer is None:
        return
    msgs = [m for r in team.robots for m in robot_messages(r, t_ns)]
    msgs += stability_messages(team.robots, monitor.latest, t_ns, res.health.status(t))
    msgs += object_messages(side, util, (p, R), (pd, Rd), err, faces, width, t_ns)
    for topic, msg in msgs:
        writer.write(topic, msg, t_ns)


def team_summary_lines(res: TeamResult) -> list[str]:
    """Human-readable summary of a team run."""
    sc, team = res.scenario, res.team
    obj = team.object.integrator.obj
    weight = obj.total_mass() * 9.81
    loads = np.array(res.loads)
    fz = -loads[:, :, 2]  # vertical force each robot holds up [N]
    p_end = res.object_pose[-1][0]
    lines = [f"scenario {sc.name} ({team.scheme}): {res.duration:g} s simulated in {res.wall_time:.2f} s "
             f"(real-time factor {res.duration / max(res.wall_time, 1e-9):.2f}x), macro step "
             f"{sc.macro_step * 1e3:g} ms",
             f"  object {obj.spec.name}: weight {weight:.3f} N; final pose "
             f"({p_end[0]:.4f}, {p_end[1]:.4f}, {p_end[2]:.4f}) m; max utilization {max(res.utilization):.3f}",
             f"  sum of vertical grasp forces at the end {fz[-1].sum():.4f} N "
             f"({100 * (fz[-1].sum() / weight - 1):+.3f} % of the weight)"]
    for k, r in enumerate(team.robots):
        lines.append(f"  {r.name} holds {r.grasp!r}: vertical force {fz[-1, k]:.4f} N "
                     f"({100 * fz[-1, k] / max(fz[-1].sum(), 1e-12):.2f} %)")
    for name, (n_min, alpha, zmp) in res.min_margins.items():
        lines.append(f"  {name} stability minima: normal force {n_min:.1f} N, force-angle measure {alpha:.1f} N rad, "
                     f"ZMP margin {zmp:.3f} m")
    err = np.array(res.tracking_error)
    lines.append(f"  object tracking error max {1e3 * err[:, 0].max():.2f} mm, {np.degrees(err[:, 1].max()):.3f} deg")
    lines.append(f"  energy balance |E - E0 - W_act| max {np.abs(res.energy_balance).max():.2e} J")
    ctrl = team.controller
    if ctrl is not None:
        bound = ", ".join(f"{g} (from t={t:.2f} s)" for g, t in ctrl.bound.items()) or "none"
        lines.append(f"  distribution QP constraints that bound: {bound}")
    for ev in res.events:
        lines.append(f"  event: {ev}")
    lines += res.health.lines()
    if res.bag is not None:
        lines.append(f"  bag: {res.bag}")
    return lines
