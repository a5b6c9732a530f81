"""object_sim: the FE object of the team (``ros2 run mm_sim object_sim --params-file F``).  Per macro step
it takes every robot's operational-space exchange record, takes one implicit generalized-α step of the object
with the robots attached (``mm_sim.team.object_side``), answers each robot's grasp load and publishes /clock;
at the publish rate /object/pose, /object/nodes, /object/utilization, /object/markers, /object/desired_pose
and /object/tracking_error.

Parameters: those of ``common.COMMON``."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from rosgraph_msgs.msg import Clock

from ..graph import LOAD_LABEL
from ..team.exchange import RobotExchange
from ..team_runner import (desired_object_pose, marker_geometry, object_messages, object_sample, topic_types,
                           tracking_error)
from .common import (LOCKSTEP_QOS, ArrayPublisher, DictPublisher, NodeStart, linger, percentiles, run_node,
                     wait_for_subscribers)


def main(args=None) -> None:
    boot = NodeStart("object_sim", None, args)
    node, p, sc, team, st, lock = boot.node, boot.params, boot.scenario, boot.team, boot.steps, boot.lock
    side = team.object
    names = [r.name for r in team.robots]
    for name in names:
        lock.subscribe(f"/{name}/exchange")
    loads = [ArrayPublisher(node, f"/{name}/grasp_load", LOAD_LABEL) for name in names]
    clock = node.create_publisher(Clock, "/clock", LOCKSTEP_QOS)
    types = dict(topic_types(names))
    user = {t: DictPublisher(node, t, k) for t, k in types.items() if t.startswith("/object/")}
    pubs, counts = list(loads), [1] * len(loads)
    for topic, pub in user.items():   # the stability monitor's run health reads utilization and tracking error
        need = int(p["recording"]) + (topic in ("/object/utilization", "/object/tracking_error"))
        if need:
            pubs.append(pub)
            counts.append(need)
    wait_for_subscribers(lock, pubs, counts)
    faces, width = marker_geometry(side.integrator.obj)
    util, (p0, R0) = object_sample(side)
    worst = {"utilization": 0.0, "position_error_m": 0.0, "orientation_error_rad": 0.0}

    def sample(n: int) -> None:
        t = n * st.h
        util, pose = object_sample(side)
        desired = desired_object_pose(sc, team.task, p0, R0, t)
        err = tracking_error(*pose, *desired)
        worst["utilization"] = max(worst["utilization"], util.max_value)
        worst["position_error_m"] = max(worst["position_error_m"], err[0])
        worst["orientation_error_rad"] = max(worst["orientation_error_rad"], err[1])
        for topic, msg in object_messages(side, util, pose, desired, err, faces, width, int(round(t * 1e9))):
            user[topic].publish(msg)

    tick = Clock()
    start = None
    compute = np.zeros(st.n)   # wall time [s] of each object step
    sample(0)
    for n in range(st.n):
        records = [RobotExchange.from_vector(lock.take(f"/{name}/exchange", n)) for name in names]
        t0 = time.perf_counter()
        if start is None:
            start = t0                    # wall time of the stepping only (not the start-up)
        answers = side.advance(records)
        compute[n] = time.perf_counter() - t0
        for pub, load in zip(loads, answers):
            pub.publish(load.to_vector())
        t_ns = int(round((n + 1) * st.h * 1e9))
        tick.clock.sec, tick.clock.nanosec = t_ns // 1_000_000_000, t_ns % 1_000_000_000
        clock.publish(tick)
        if (n + 1) % st.every == 0:
            sample(n + 1)   # after answering: the robots integrate meanwhile
    wall = time.perf_counter() - start if start is not None else 0.0
    if p["run_dir"]:
        out = Path(p["run_dir"])
        s = side.state
        np.savez(out / "object.npz", step=st.n, x=s.x, R=s.R if s.R is not None else np.zeros(0), v=s.v,
                 wrenches=side.wrenches)
        (out / "object.json").write_text(json.dumps({"steps": st.n, "sim_time_s": st.n * st.h,
                                                     "wall_time_s": wall, "step_compute_ms": percentiles(compute),
                                                     **worst}))
    node.get_logger().info(f"done: {st.n} steps in {wall:.2f} s of wall time (real-time factor "
                           f"{st.n * st.h / max(wall, 1e-9):.2f}x); max utilization {worst['utilization']:.3f}")
    linger(lock, [*loads, *user.values()])


entry = run_node(main)
