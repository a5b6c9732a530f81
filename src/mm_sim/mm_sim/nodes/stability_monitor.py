"""stability_monitor: the stability margins of every robot (``ros2 run mm_sim stability_monitor
--params-file F``): at every control step, from each robot's /mmK/sim_state, the wheel ground reactions,
N_min margin, friction utilization, force-angle measure and ZMP margin (``mm_controller.stability``) with
levels and debounced events as in the in-process run; /mmK/stability and /diagnostics at the publish rate.

A separate node rather than a part of robot_sim: it is off the lock-step's critical path (nothing waits for
it), so the margins cost the team no step time on a machine with a free core, and a user can swap it for
their own measure without touching the physics.

Parameters: those of ``common.COMMON``."""

from __future__ import annotations

import json
from pathlib import Path

from mm_controller.stability import Thresholds

from ..team_runner import Monitor, stability_messages, topic_types
from .common import DictPublisher, NodeStart, linger, run_node, subscribe_states, take_states, wait_for_subscribers


def main(args=None) -> None:
    boot = NodeStart("stability_monitor", None, args)
    node, p, sc, team, st, lock = boot.node, boot.params, boot.scenario, boot.team, boot.steps, boot.lock
    robots = team.robots
    subscribe_states(lock, robots)
    types = dict(topic_types([r.name for r in robots]))
    user = {t: DictPublisher(node, t, k) for t, k in types.items() if t.endswith("/stability") or t == "/diagnostics"}
    if p["recording"]:
        wait_for_subscribers(lock, list(user.values()), [1] * len(user))
    monitor = Monitor(team, Thresholds(sc.warn_fraction, sc.n_min_fraction))

    def publish(n: int) -> None:
        for topic, msg in stability_messages(robots, monitor.latest, int(round(n * st.h * 1e9))):
            user[topic].publish(msg)

    publish(0)
    for n in st.control_steps(include_end=True):
        if n == 0:
            continue
        for r, s in zip(robots, take_states(lock, robots, n)):
            r.q, r.eta, r.eta_dot, r.u, r.load, r.n = s.q, s.eta, s.eta_dot, s.u, s.load, n
        monitor.update()
        if n % st.every == 0:
            publish(n)
    if p["run_dir"]:
        (Path(p["run_dir"]) / "monitor.json").write_text(json.dumps(
            {"min_margins": {k: list(v) for k, v in monitor.min.items()}, "events": monitor.events}))
    linger(node, list(user.values()))


entry = run_node(main)
