"""object_sim: the FE object of the team (``ros2 run mm_sim object_sim --params-file F``).  Per macro step
it takes every robot's operational-space exchange record, takes one implicit generalized-α step of the object
with the robots attached (``mm_sim.team.object_side``), answers each robot's grasp load and publishes /clock;
at the publish rate /object/pose, /object/nodes, /object/utilization, /object/markers, /object/desired_pose
and /object/tracking_error (``mm_sim.team.observe``).

Parameters: those of ``common.COMMON``."""

from __future__ import annotations

import time

import numpy as np
from rosgraph_msgs.msg import Clock

from ..progress import STATUS_PERIOD, write_status
from ..scenario import carry_task
from ..team.assembly import object_side
from ..team.exchange import RobotExchange
from ..team.observe import ObjectObserver
from ..topics import CLOCK_TOPIC, EXCHANGE, HEALTH_INPUTS, LOAD, ObjectMessages, robot_topic, stamp_ns, topic_types
from .common import LOCKSTEP_QOS, ArrayPublisher, DictPublisher, NodeStart, linger, percentiles, run_node, \
    wait_for_subscribers


def main(args=None) -> None:
    boot = NodeStart("object_sim", None, args)
    node, p, sc, st, lock = boot.node, boot.params, boot.scenario, boot.steps, boot.lock
    side = object_side(boot.startup)
    observer = ObjectObserver(sc, side, carry_task(sc) if boot.carry else None)
    messages = ObjectMessages(side)
    for name in boot.names:
        lock.subscribe(robot_topic(name, EXCHANGE))
    loads = [ArrayPublisher(node, robot_topic(name, LOAD)) for name in boot.names]
    clock = node.create_publisher(Clock, CLOCK_TOPIC, LOCKSTEP_QOS)
    user = {t: DictPublisher(node, t, k) for t, k in topic_types(boot.names) if t.startswith("/object/")}
    pubs, counts = list(loads), [1] * len(loads)
    for topic, pub in user.items():   # the stability monitor's run health reads utilization and tracking error
        need = int(p["recording"]) + (topic in HEALTH_INPUTS)
        if need:
            pubs.append(pub)
            counts.append(need)
    wait_for_subscribers(lock, pubs, counts)
    boot.begin()

    def sample(n: int) -> None:
        for topic, msg in messages(observer.sample(n * st.h), stamp_ns(n, st.h)):
            user[topic].publish(msg)

    tick = Clock()
    start, first_step, shown = None, None, time.monotonic()
    compute = np.zeros(st.n)   # wall time [s] of each object step
    sample(0)
    for n in range(st.n):
        records = [RobotExchange.from_vector(lock.take(robot_topic(name, EXCHANGE), n)) for name in boot.names]
        t0 = time.perf_counter()
        if start is None:
            start, first_step = t0, time.time()   # the stepping only (not the start-up); epoch for the launcher
        answers = side.advance(records)
        compute[n] = time.perf_counter() - t0
        for pub, load in zip(loads, answers):
            pub.publish(load.to_vector())
        t_ns = stamp_ns(n + 1, st.h)
        tick.clock.sec, tick.clock.nanosec = t_ns // 1_000_000_000, t_ns % 1_000_000_000
        clock.publish(tick)
        if (n + 1) % st.every == 0:
            sample(n + 1)   # after answering: the robots integrate meanwhile
        if p["run_dir"] and (time.monotonic() - shown > STATUS_PERIOD or n + 1 == st.n):
            write_status(p["run_dir"], n + 1, st.n, st.h, time.perf_counter() - start)   # what mm launch shows
            shown = time.monotonic()
    wall = time.perf_counter() - start if start is not None else 0.0
    s = side.state
    boot.result("object", {"steps": st.n, "sim_time_s": st.n * st.h, "wall_time_s": wall, "first_step_unix_s": first_step,
                           "step_compute_ms": percentiles(compute), **observer.worst},
                {"step": st.n, "x": s.x, "R": s.R if s.R is not None else np.zeros(0), "v": s.v,
                 "wrenches": side.wrenches})
    node.get_logger().info(f"done: {st.n} steps in {wall:.2f} s of wall time (real-time factor "
                           f"{st.n * st.h / max(wall, 1e-9):.2f}x); max utilization {observer.worst['utilization']:.3f}")
    linger(lock, [*loads, *user.values()])


entry = run_node(main)
