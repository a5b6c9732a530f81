"""In-process run of a team scenario (robots + object): step the team, sample at ``publish_hz``, record.

Topics (all stamped with sim time; frames ../shared/NOTES.md):
/mmK/odom (nav_msgs/Odometry), /mmK/joint_states (sensor_msgs/JointState),
/mmK/grasp_wrench (geometry_msgs/WrenchStamped: the wrench of the object on the end effector, world axes,
at the grasp point), /object/pose (geometry_msgs/PoseStamped), /object/nodes (geometry_msgs/PoseArray),
/object/utilization (std_msgs/Float64MultiArray, layout in conversions.msg_from_utilization),
/object/markers (visualization_msgs/MarkerArray).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mm_object_fem.limits import utilization
from mm_object_fem.meshes import boundary_faces
from mm_object_fem.model import object_pose

from .conversions import (FLOAT64_MULTI_ARRAY, JOINT_STATE, MARKER_ARRAY, ODOMETRY, POSE_ARRAY, POSE_STAMPED,
                          WRENCH_STAMPED, msg_from_joint_state, msg_from_nodes, msg_from_object_markers,
                          msg_from_odometry, msg_from_pose, msg_from_utilization, msg_from_wrench)
from .runner import joint_state_arrays
from .scenario import Scenario
from .team.assembly import build_team
from .team.coupled import TeamSimulation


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
    object_pose: list = field(default_factory=list)    # (p (3,), R (3,3))
    utilization: list = field(default_factory=list)    # max utilization
    energy_balance: list = field(default_factory=list)  # E(t) − E(0) − W_actuators(t) [J]


def _topics(writer, team: TeamSimulation) -> None:
    for r in team.robots:
        writer.add_topic(f"/{r.name}/odom", ODOMETRY)
        writer.add_topic(f"/{r.name}/joint_states", JOINT_STATE)
        writer.add_topic(f"/{r.name}/grasp_wrench", WRENCH_STAMPED)
    for topic, kind in (("/object/pose", POSE_STAMPED), ("/object/nodes", POSE_ARRAY),
                        ("/object/utilization", FLOAT64_MULTI_ARRAY), ("/object/markers", MARKER_ARRAY)):
        writer.add_topic(topic, kind)


def run_team(scenario: Scenario, duration: float | None = None, record: Path | None = None,
             scheme: str | None = None) -> TeamResult:
    """Run a team scenario in-process for ``duration`` [s] (default: the scenario's)."""
    duration = scenario.duration if duration is None else duration
    team = build_team(scenario, scheme)
    n_steps = int(round(duration / scenario.macro_step))
    every = int(round(1.0 / (scenario.publish_hz * scenario.macro_step)))
    obj = team.object.integrator.obj
    faces = boundary_faces(obj.cells) if obj.kind == "tet" else None
    width = float(obj.spec.mesh.params.get("width", 2 * obj.spec.mesh.params.get("radius", 0.025))) \
        if obj.kind == "beam" else 0.0
    writer = None
    if record is not None:
        from .bag import BagWriter
        writer = BagWriter(Path(record))
        _topics(writer, team)
    E0 = team.energy()
    res = TeamResult(scenario, team, duration, 0.0, Path(record) if record is not None else None)
    start = time.perf_counter()
    try:
        for k in range(n_steps + 1):
            if k % every == 0:
                _sample(res, team, writer, E0, faces, width)
            if k < n_steps:
                team.step()
    finally:
        if writer is not None:
            writer.close()
    res.wall_time = time.perf_counter() - start
    return res


def _sample(res: TeamResult, team: TeamSimulation, writer, E0: float, faces, width: float) -> None:
    t = team.t
    t_ns = int(round(t * 1e9))
    side = team.object
    s = side.state
    obj = side.integrator.obj
    loads = np.array([r.load for r in team.robots])
    p, R = object_pose(obj, s.x, s.R)
    util = utilization(obj, s.x, s.R, {g: w for g, w in zip(side.grasps, side.wrenches)})
    res.t.append(t)
    res.loads.append(loads)
    res.object_pose.append((p, R))
    res.utilization.append(util.max_value)
    res.energy_balance.append(team.energy() - E0 - team.actuator_work())
    if writer is None:
        return
    for r, w in zip(team.robots, loads):
        mm = r.mm
        names, pos, vel, eff, v = joint_state_arrays(mm, r.q, r.eta, r.u)
        writer.write(f"/{r.name}/odom", msg_from_odometry(r.name, t_ns, r.q, v[:3], mm.spec.platform.com_height), t_ns)
        writer.write(f"/{r.name}/joint_states", msg_from_joint_state(t_ns, names, pos, vel, eff), t_ns)
        writer.write(f"/{r.name}/grasp_wrench", msg_from_wrench(t_ns, w), t_ns)
    writer.write("/object/pose", msg_from_pose(t_ns, p, R), t_ns)
    writer.write("/object/nodes", msg_from_nodes(t_ns, s.x, s.R), t_ns)
    writer.write("/object/utilization", msg_from_utilization(util.max_value, util.grasps, util.elements), t_ns)
    writer.write("/object/markers", msg_from_object_markers(
        t_ns, obj.kind, s.x, obj.cells, faces, util.elements, [s.frames[g].p for g in side.grasps], width), t_ns)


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
    lines.append(f"  energy balance |E - E0 - W_act| max {np.abs(res.energy_balance).max():.2e} J")
    if res.bag is not None:
        lines.append(f"  bag: {res.bag}")
    return lines
