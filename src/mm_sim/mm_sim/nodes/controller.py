"""controller: the centralized augmented-object controller of a carry task (``ros2 run mm_sim controller
--params-file F``): at every control step it takes every robot's /mmK/sim_state, computes the efforts
(``mm_controller.team_control.CarryController``: eq. 23, the distribution QP, eq. 21) and answers each robot's
/mmK/effort_command.

Parameters: those of ``common.COMMON`` and ``corrupt_from`` [s of sim time; 0: never]: from then on publish NaN
efforts (fault injection for testing the robots' safe stop)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..graph import EFFORT_LABEL
from ..team.exchange import effort_vector
from .common import (ArrayPublisher, NodeStart, ParameterError, linger, run_node, subscribe_states, take_states,
                     wait_for_subscribers)


def main(args=None) -> None:
    boot = NodeStart("controller", {"corrupt_from": (float, 0.0)}, args)
    node, p, sc, team, st, lock = boot.node, boot.params, boot.scenario, boot.team, boot.steps, boot.lock
    ctrl = team.controller
    if ctrl is None:
        raise ParameterError(f"{node.get_fully_qualified_name()}: parameter 'scenario': {sc.source} has no carry "
                             "task (its robots hold their own control)")
    robots = team.robots
    subscribe_states(lock, robots)
    efforts = [ArrayPublisher(node, f"/{r.name}/effort_command", EFFORT_LABEL) for r in robots]
    wait_for_subscribers(lock, efforts, [1] * len(efforts))
    for n in st.control_steps():
        states = take_states(lock, robots, n)
        us = ctrl(n * st.h, [(s.q, s.eta, s.eta_dot, s.load) for s in states])
        if 0.0 < p["corrupt_from"] <= n * st.h:   # fault injection (testing): NaN efforts from then on
            us = [np.full_like(u, np.nan) for u in us]
        for pub, u in zip(efforts, us):
            pub.publish(effort_vector(n, u))
    if p["run_dir"]:
        (Path(p["run_dir"]) / "controller.json").write_text(json.dumps({"bound": ctrl.bound}))
    linger(node, efforts)


entry = run_node(main)
