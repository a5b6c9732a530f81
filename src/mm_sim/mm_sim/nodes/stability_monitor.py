"""stability_monitor: the stability margins of every robot (``ros2 run mm_sim stability_monitor
--params-file F``): at every control step, from each robot's /mmK/sim_state, the wheel ground reactions,
N_min margin, friction utilization, force-angle measure and ZMP margin (``mm_controller.stability``) with
levels and debounced events as in the in-process run; /mmK/stability and /diagnostics at the publish rate.
/diagnostics also carries the run's ``object/health`` status (``mm_sim.health.RunHealth``), fed from
/object/utilization, /object/tracking_error and the controller's /controller/distribution.

A separate node rather than a part of robot_sim: it is off the lock-step's critical path (nothing waits for
it), so the margins cost the team no step time on a machine with a free core, and a user can swap it for
their own measure without touching the physics.

Parameters: those of ``common.COMMON``."""

from __future__ import annotations

import json
from pathlib import Path

from mm_controller.force_distribution import Distribution
from mm_controller.stability import Thresholds

from ..health import RunHealth
from ..team_runner import DISTRIBUTION_TOPIC, Monitor, stability_messages, topic_types
from .common import DictPublisher, NodeStart, linger, run_node, subscribe_states, take_states, wait_for_subscribers


def main(args=None) -> None:
    boot = NodeStart("stability_monitor", None, args)
    node, p, sc, team, st, lock = boot.node, boot.params, boot.scenario, boot.team, boot.steps, boot.lock
    robots = team.robots
    subscribe_states(lock, robots)
    carry = team.controller is not None
    for topic in ("/object/utilization", "/object/tracking_error"):   # k-th message: sample k
        lock.subscribe(topic, counted=True)
    if carry:
        lock.subscribe(DISTRIBUTION_TOPIC)
        # the controller's publisher must be known before "no publisher" can mean "the controller is gone"
        lock.spin_until(lambda: node.count_publishers(DISTRIBUTION_TOPIC) > 0, f"a publisher on {DISTRIBUTION_TOPIC}")
    types = dict(topic_types([r.name for r in robots]))
    user = {t: DictPublisher(node, t, k) for t, k in types.items() if t.endswith("/stability") or t == "/diagnostics"}
    if p["recording"]:
        wait_for_subscribers(lock, list(user.values()), [1] * len(user))
    monitor = Monitor(team, Thresholds(sc.warn_fraction, sc.n_min_fraction))
    health = RunHealth(sc, team.task)
    side = team.object
    n_elements = len(side.integrator.obj.cells)
    last_error = [(0.0, 0.0)]

    def observe_object(n: int) -> None:
        """The object's utilization and tracking error of the sample at step n (as object_sim published
        them: [max, grasps…, elements…] and [position error, orientation error])."""
        u = lock.take("/object/utilization", n // st.every)
        e = lock.take("/object/tracking_error", n // st.every)
        m = len(u) - 1 - n_elements
        health.utilization(n * st.h, float(u[0]), dict(zip(side.grasps[:m], u[1:1 + m])), u[1 + m:])
        last_error[0] = (float(e[0]), float(e[1]))
        if n == st.n:
            health.finish(n * st.h, last_error[0])

    def observe_distribution(n: int) -> None:
        """The controller's QP of control step n; skipped when the controller is gone (fault mode) or has moved
        past n (a resumed controller starts later)."""
        box = lock.inbox[DISTRIBUTION_TOPIC]
        lock.spin_until(lambda: n in box or (box and max(box) > n) or node.count_publishers(DISTRIBUTION_TOPIC) == 0,
                        f"{DISTRIBUTION_TOPIC} of step {n}")
        if n not in box:
            return
        least, violation = Distribution.flags_from_vector(box.pop(n)[1:])   # data[0] is the step
        health.distribution(n * st.h, least, violation)

    def publish(n: int) -> None:
        observe_object(n)
        for topic, msg in stability_messages(robots, monitor.latest, int(round(n * st.h * 1e9)),
                                             health.status(n * st.h)):
            user[topic].publish(msg)

    publish(0)
    for n in st.control_steps(include_end=True):
        if n == 0:
            continue
        for r, s in zip(robots, take_states(lock, robots, n)):
            r.set_state(s.q, s.eta, s.eta_dot, s.u, s.load, n)   # evaluated once for the margins
        monitor.update()
        if carry:
            observe_distribution(n - st.control_every)
        if n % st.every == 0:
            publish(n)
    if st.n % st.every:   # the last step is no publish instant: the task is judged at the last sample
        health.finish(st.n * st.h, last_error[0])
    if p["run_dir"]:
        (Path(p["run_dir"]) / "monitor.json").write_text(json.dumps(
            {"min_margins": {k: list(v) for k, v in monitor.min.items()}, "events": monitor.events,
             "health": health.to_dict()}))
    for line in [*monitor.events, *health.lines()]:
        node.get_logger().info(line.strip())
    linger(lock, list(user.values()))


entry = run_node(main)
