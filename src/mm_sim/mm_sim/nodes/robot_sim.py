"""robot_sim: one mobile manipulator of the team (``ros2 run mm_sim robot_sim --ros-args -r __ns:=/mm1
--params-file F``).  Integrates the robot's reduced dynamics (eq. 20) under the object's grasp load (eq. 17),
macro step by macro step in lock-step (``mm_sim.graph``); publishes /mmK/odom, /mmK/joint_states and
/mmK/grasp_wrench at the scenario's publish rate.

Parameters: those of ``common.COMMON`` and ``robot`` (the robot's name in the scenario)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..graph import EXCHANGE_LABEL, STATE_LABEL
from ..team.exchange import GraspLoad, RobotState
from ..team_runner import robot_messages, topic_types
from .common import (ArrayPublisher, DictPublisher, NodeStart, ParameterError, linger, percentiles, run_node,
                     wait_for_subscribers)


def main(args=None) -> None:
    boot = NodeStart("robot_sim", {"robot": (str, None)}, args)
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

    latency, effort_wait = np.zeros(st.n), []   # wall time [s] of the exchange round trip / the effort wait
    for n in range(st.n):
        if n % st.every == 0:
            publish_user(n)   # the state at t_n with the efforts held over the last step, as mm sim records it
        if n % st.control_every == 0:
            state_pub.publish(RobotState(n, r.q, r.eta, r.eta_dot, r.u, r.load).to_vector())
            if driven:
                t0 = time.perf_counter()
                r.u = lock.take(f"{ns}/effort_command", n)[1:]
                effort_wait.append(time.perf_counter() - t0)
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
                                                        "effort_wait_ms": percentiles(effort_wait)}))
    linger(node, [state_pub, exchange_pub, *user.values()])


entry = run_node(main)
