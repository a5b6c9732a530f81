"""controller: the centralized augmented-object controller of a carry task (``ros2 run mm_sim controller
--params-file F``): at every control step it takes every robot's /mmK/sim_state, computes the efforts
(``mm_controller.team_control.CarryController``: eq. 23, the distribution QP, eq. 21) and answers each robot's
/mmK/effort_command.

Parameters: those of ``common.COMMON``."""

from __future__ import annotations

import json
from pathlib import Path

from ..graph import EFFORT_LABEL, steps
from ..scenario import load_scenario
from ..team.assembly import build_team
from ..team.exchange import RobotState, effort_vector
from .common import (ArrayPublisher, Lockstep, ParameterError, linger, make_node, read_parameters, run_node,
                     wait_for_subscribers)


def main(args=None) -> None:
    node = make_node("controller", args)
    p = read_parameters(node, {})
    sc = load_scenario(p["scenario"])
    team = build_team(sc)
    ctrl = team.controller
    if ctrl is None:
        raise ParameterError(f"{node.get_fully_qualified_name()}: parameter 'scenario': {sc.source} has no carry "
                             "task (its robots hold their own control)")
    robots = team.robots
    st = steps(sc, p["duration"])
    lock = Lockstep(node, p["step_timeout"], p["callback_delay_max"])
    for r in robots:
        lock.subscribe(f"/{r.name}/sim_state")
    efforts = [ArrayPublisher(node, f"/{r.name}/effort_command", EFFORT_LABEL) for r in robots]
    wait_for_subscribers(lock, efforts, [1] * len(efforts))
    sizes = [(r.q.size, r.mm.n_eta, r.u.size) for r in robots]
    for n in st.control_steps():
        states = [RobotState.from_vector(lock.take(f"/{r.name}/sim_state", n), *size) for r, size in zip(robots, sizes)]
        us = ctrl(n * st.h, [(s.q, s.eta, s.eta_dot, s.load) for s in states])
        for pub, u in zip(efforts, us):
            pub.publish(effort_vector(n, u))
    if p["run_dir"]:
        (Path(p["run_dir"]) / "controller.json").write_text(json.dumps({"bound": ctrl.bound}))
    linger(node, efforts)


entry = run_node(main)
