"""controller: the centralized augmented-object controller of a carry task (``ros2 run mm_sim controller
--params-file F``): at every control step it takes every robot's /mmK/sim_state, computes the efforts
(``mm_controller.team_control.CarryController``: eq. 23, the distribution QP, eq. 21), answers each robot's
/mmK/effort_command and publishes the QP's outcome on /controller/distribution (a WARN in its log when the QP
had no feasible solution and the least-violation one was commanded).

Parameters: those of ``common.COMMON``, ``resume`` (join a running graph whose robots braked to a stop after
the controller was lost: the carry goes on from where the team stands) and ``corrupt_from`` [s of sim time;
0: never]: from then on publish NaN efforts (fault injection for testing the robots' safe stop)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from mm_controller.force_distribution import DISTRIBUTION_LABELS

from ..conversions import FLOAT64_MULTI_ARRAY, msg_from_distribution
from ..graph import EFFORT_LABEL
from ..team.exchange import effort_vector
from ..team_runner import DISTRIBUTION_TOPIC
from .common import (ArrayPublisher, DictPublisher, NodeStart, ParameterError, linger, run_node, subscribe_states,
                     take_states, wait_for_subscribers)


def main(args=None) -> None:
    # UDP only for this process: a controller that dies by SIGKILL (the safe-stop case) must not leave a
    # shared-memory port of its readers locked — seen here: the recorder, which now reads /controller/distribution,
    # received nothing more from any node after the controller was killed mid-write.  The lock-step and the robots'
    # fault handling do not depend on the transport; the messages are small.
    os.environ.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    boot = NodeStart("controller", {"corrupt_from": (float, 0.0), "resume": (bool, False)}, args)
    node, p, sc, team, st, lock = boot.node, boot.params, boot.scenario, boot.team, boot.steps, boot.lock
    ctrl = team.controller
    if ctrl is None:
        raise ParameterError(f"{node.get_fully_qualified_name()}: parameter 'scenario': {sc.source} has no carry "
                             "task (its robots hold their own control)")
    robots = team.robots
    subscribe_states(lock, robots)
    efforts = [ArrayPublisher(node, f"/{r.name}/effort_command", EFFORT_LABEL) for r in robots]
    qp = DictPublisher(node, DISTRIBUTION_TOPIC, FLOAT64_MULTI_ARRAY)   # the stability monitor's run health
    wait_for_subscribers(lock, [*efforts, qp], [1] * len(efforts) + [1 + p["recording"]])
    first = 0
    if p["resume"]:   # join a running graph whose robots stopped without a controller
        first = _resume(lock, ctrl, robots, st)
    infeasible, phase = False, ""
    for n in st.control_steps():
        if n < first:
            continue
        now = ctrl.task.phase(n * st.h).split(" (")[0]
        if now != phase:
            phase = now
            node.get_logger().info(f"t = {n * st.h:.3f} s: task phase {phase}")
        for r, s in zip(robots, take_states(lock, robots, n)):
            r.set_state(s.q, s.eta, s.eta_dot, s.u, s.load, n)   # each robot's state evaluated once
        us = ctrl(n * st.h, [(r.data, r.eta_dot, r.load) for r in robots])
        if 0.0 < p["corrupt_from"] <= n * st.h:   # fault injection (testing): NaN efforts from then on
            us = [np.full_like(u, np.nan) for u in us]
        for pub, u in zip(efforts, us):
            pub.publish(effort_vector(n, u))
        sol = ctrl.last_distribution
        qp.publish(msg_from_distribution(n, sol.vector(), DISTRIBUTION_LABELS))
        if sol.least_violation != infeasible:
            infeasible = sol.least_violation
            log = node.get_logger()
            (log.warning if infeasible else log.info)(
                f"t = {n * st.h:.3f} s: distribution QP " + (f"infeasible, least-violation solution commanded "
                                                             f"(scaled violation {sol.max_violation:.3g})"
                                                             if infeasible else "feasible again"))
    if p["run_dir"]:
        (Path(p["run_dir"]) / "controller.json").write_text(json.dumps({"bound": ctrl.bound}))
    node.get_logger().info("done: QP constraints that bound: " + (", ".join(f"{g} (from t={t:.2f} s)" for g, t in
                                                                            ctrl.bound.items()) or "none"))
    linger(lock, [*efforts, qp])


def _resume(lock, ctrl, robots, st) -> int:
    """Wait for the robots' states, take the latest control step every robot has reported, place the team
    on the path there (the formation point: the mean of the rear-axle midpoints) and re-time the rest of the
    carry from rest (``ResumedCarry``).  Returns that step: the first one answered."""
    import time

    import numpy as np

    from mm_controller.team_control import rear_axle_point
    from mm_controller.trajectory import ResumedCarry

    from ..team.exchange import RobotState

    boxes = [lock.inbox[f"/{r.name}/sim_state"] for r in robots]
    lock.spin_until(lambda: bool(set.intersection(*(set(b) for b in boxes))), "robot states to resume from")
    end = time.monotonic() + 0.2   # take in the backlog for 0.2 s (the robots keep stepping meanwhile)
    while time.monotonic() < end:
        lock.executor.spin_once(timeout_sec=0.0)
    n0 = max(set.intersection(*(set(b) for b in boxes)))
    for b in boxes:
        for k in [k for k in b if k < n0]:
            del b[k]
    # the states of step n0, read without taking them (the first answer below takes them)
    states = [RobotState.from_vector(b[n0], r.q.size, r.mm.n_eta, r.u.size) for b, r in zip(boxes, robots)]
    s_r = ResumedCarry.arc_length_at(ctrl.task, np.mean([rear_axle_point(rc, s.q) for rc, s in
                                                         zip(ctrl.robots, states)], axis=0))
    for r, s in zip(robots, states):
        r.set_state(s.q, s.eta)
    p_o, R_o = ctrl.object_pose([r.data for r in robots])
    ctrl.task = ResumedCarry(ctrl.task, n0 * st.h, s_r, p_o, R_o)
    lock.node.get_logger().info(f"resuming at step {n0} (t = {n0 * st.h:.3f} s) from arc length {s_r:.3f} m")
    return n0


entry = run_node(main)
