"""robot_sim: one mobile manipulator of the team (``ros2 run mm_sim robot_sim --ros-args -r __ns:=/mm1
--params-file F``).  Integrates the robot's reduced dynamics (eq. 20) under the object's grasp load (eq. 17),
macro step by macro step in lock-step (``mm_sim.graph``); publishes /mmK/odom, /mmK/joint_states and
/mmK/grasp_wrench at the scenario's publish rate.

Safety: the controller's efforts must arrive within ``command_timeout`` s of wall time (default 3; the first
one within ``step_timeout``, the controller's start-up); NaN, inf or
wrong-length commands are rejected and counted.  Without a valid command the robot enters fault mode — the
lock-step with the controller is suspended (what follows depends on when the timeout struck) — brakes to a stop
with ``mm_controller.low_level.BrakeToStop`` (every robot on the same time scale: the task's speed over
``brake_deceleration``, default 0.5 m/s²), publishes an ERROR status on /diagnostics and keeps stepping with
the object.

Parameters: those of ``common.COMMON``, ``robot`` (the robot's name in the scenario), ``command_timeout`` [s],
``brake_deceleration`` [m/s²]."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from mm_controller.low_level import BrakeToStop

from ..conversions import DIAGNOSTIC_ARRAY, msg_from_diagnostics
from ..graph import EXCHANGE_LABEL, STATE_LABEL
from ..team.exchange import GraspLoad, RobotState
from ..team_runner import robot_messages, topic_types
from .common import (ArrayPublisher, DictPublisher, NodeStart, ParameterError, StepTimeout, linger, percentiles,
                     run_node, wait_for_subscribers)


def main(args=None) -> None:
    boot = NodeStart("robot_sim", {"robot": (str, None), "command_timeout": (float, 3.0),
                                   "brake_deceleration": (float, 0.5)}, args)
    node, p, sc, team, st, lock = boot.node, boot.params, boot.scenario, boot.team, boot.steps, boot.lock
    names = [r.name for r in team.robots]
    if p["robot"] not in names:
        raise ParameterError(f"{node.get_fully_qualified_name()}: parameter 'robot': {p['robot']!r} is not a robot "
                             f"of {sc.source} ({', '.join(names)})")
    r = team.robots[names.index(p["robot"])]
    ns = f"/{r.name}"
    driven = team.controller is not None
    if driven:
        lock.subscribe(f"{ns}/effort_command")
    lock.subscribe(f"{ns}/grasp_load")
    state_pub = ArrayPublisher(node, f"{ns}/sim_state", STATE_LABEL)
    exchange_pub = ArrayPublisher(node, f"{ns}/exchange", EXCHANGE_LABEL)
    types = dict(topic_types(names))
    user = {t: DictPublisher(node, t, types[t]) for t in (f"{ns}/odom", f"{ns}/joint_states", f"{ns}/grasp_wrench")}
    pubs, counts = [state_pub, exchange_pub], [2 if driven else 1, 1]   # controller + monitor; object_sim
    if p["recording"]:
        pubs, counts = pubs + list(user.values()), counts + [1] * len(user)
    wait_for_subscribers(lock, pubs, counts)

    def publish_user(n: int) -> None:
        for topic, msg in robot_messages(r, int(round(n * st.h * 1e9))):
            user[topic].publish(msg)

    if p["brake_deceleration"] <= 0.0 or p["command_timeout"] <= 0.0:
        raise ParameterError(f"{node.get_fully_qualified_name()}: parameter 'brake_deceleration' and "
                             "'command_timeout': must be positive")
    diagnostics = DictPublisher(node, "/diagnostics", DIAGNOSTIC_ARRAY)
    brake, fault = None, {"step": None, "rejected": 0, "resumed_step": None}
    stop_time = max(sc.task.speed, 1e-3) / p["brake_deceleration"]   # the team's common braking time [s]

    def valid_command(x: np.ndarray) -> bool:
        """[step, u] with the robot's number of efforts, all finite."""
        return x.size == r.u.size + 1 and bool(np.all(np.isfinite(x)))

    def command(n: int):
        """The controller's efforts of step n, or None once command_timeout s of wall time passed without a
        valid one (NaN, inf or a wrong length are rejected and counted)."""
        topic = f"{ns}/effort_command"
        # the first command may take the controller's start-up: it gets the start-up timeout
        deadline = time.monotonic() + (p["step_timeout"] if n == 0 else p["command_timeout"])
        while True:
            box = lock.inbox[topic]
            try:
                lock.spin_until(lambda: n in box or time.monotonic() > deadline, f"{topic} of step {n}")
            except StepTimeout:
                return None
            if n not in box:
                return None
            x = box.pop(n)
            for k in [k for k in box if k < n]:   # stale answers (a resuming controller's backlog)
                del box[k]
            if valid_command(x):
                return x[1:]
            fault["rejected"] += 1
            node.get_logger().error(f"rejected {topic} of step {n}: {x.size - 1} values, finite: "
                                    f"{bool(np.all(np.isfinite(x)))} (expected {r.u.size} finite efforts)")

    def publish_fault(n: int) -> None:
        diagnostics.publish(msg_from_diagnostics(int(round(n * st.h * 1e9)), [{
            "level": 2, "name": f"{r.name}/safety", "hardware_id": r.name,
            "message": f"controller lost at t={fault['step'] * st.h:.3f} s: braking to a stop within {stop_time:.2f} s",
            "values": {"fault_step": str(fault["step"]), "rejected_commands": str(fault["rejected"])}}]))

    def controller_back() -> bool:
        """Any valid effort command waiting (of any step): the controller is there again."""
        lock.spin_some()
        box = lock.inbox[f"{ns}/effort_command"]
        back = any(valid_command(x) for x in box.values())
        box.clear()
        return back

    def publish_resumed(n: int) -> None:
        diagnostics.publish(msg_from_diagnostics(int(round(n * st.h * 1e9)), [{
            "level": 0, "name": f"{r.name}/safety", "hardware_id": r.name,
            "message": f"controller back at t={n * st.h:.3f} s: fault mode left", "values": {}}]))

    latency, effort_wait = np.zeros(st.n), []   # wall time [s] of the exchange round trip / the effort wait
    for n in range(st.n):
        if n % st.every == 0:
            publish_user(n)   # the state at t_n with the efforts held over the last step, as mm sim records it
            if brake is not None:
                publish_fault(n)
        if n % st.control_every == 0:
            state_pub.publish(RobotState(n, r.q, r.eta, r.eta_dot, r.u, r.load).to_vector())
        if driven and brake is None and n % st.control_every == 0:
            t0 = time.perf_counter()
            u = command(n)
            effort_wait.append(time.perf_counter() - t0)
            if u is None:   # fault mode: the lock-step with the controller is suspended from here on
                fault["step"] = n
                brake = BrakeToStop(r.mm, n * st.h, r.q, r.eta, stop_time)
                node.get_logger().error(f"no valid effort command of step {n} within {p['command_timeout']:g} s: "
                                        f"braking to a stop within {stop_time:.2f} s")
                publish_fault(n)
            else:
                r.u = u
        if brake is not None and n % st.control_every == 0:
            r.u = brake(n * st.h, r.data, r.load)
            if controller_back():   # a (restarted) controller answers: the lock-step resumes next control step
                brake, fault["resumed_step"] = None, n
                node.get_logger().info(f"controller back at step {n}: leaving fault mode")
                publish_resumed(n)
        exchange_pub.publish(r.exchange().to_vector())
        t0 = time.perf_counter()
        load = GraspLoad.from_vector(lock.take(f"{ns}/grasp_load", n)).wrench
        latency[n] = time.perf_counter() - t0
        r.advance(load)
    if st.n % st.every == 0:
        publish_user(st.n)
    if st.n % st.control_every == 0:
        state_pub.publish(RobotState(st.n, r.q, r.eta, r.eta_dot, r.u, r.load).to_vector())
    if p["run_dir"]:
        out = Path(p["run_dir"])
        np.savez(out / f"{r.name}.npz", step=st.n, q=r.q, eta=r.eta, eta_dot=r.eta_dot, u=r.u, load=r.load)
        (out / f"{r.name}.json").write_text(json.dumps({"robot": r.name, "steps": st.n, "work": r.work,
                                                        "exchange_latency_ms": percentiles(latency),
                                                        "effort_wait_ms": percentiles(effort_wait),
                                                        "fault_step": fault["step"],
                                                        "rejected_commands": fault["rejected"],
                                                        "resumed_step": fault["resumed_step"]}))
    node.get_logger().info(f"done: {st.n} steps; actuator work {r.work:.3f} J; exchange round trip median "
                           f"{np.median(latency) * 1e3 if st.n else 0.0:.2f} ms"
                           + (f"; fault mode from step {fault['step']}" if fault["step"] is not None else ""))
    linger(lock, [state_pub, exchange_pub, diagnostics, *user.values()])


entry = run_node(main)
