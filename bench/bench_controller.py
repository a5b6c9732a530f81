"""The controller and the stability margins as their nodes run them, replayed from a two_mm_beam carry.

An in-process run records, at every control step, each robot's state as the controller node receives it
(/mmK/sim_state: q, η, η̇, u, the grasp load).  A fresh team (same scenario) then replays the steps in order
with the calls the nodes make: the controller node evaluates every robot's state once (``RobotSide.set_state``)
and calls the ``CarryController``; the stability monitor evaluates a state and computes its margins (ground
reactions included).  The replay's efforts equal the run's (checked), so the timed work is the run's work.
Prints medians and 90th percentiles over the control steps of one run [ms].
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from mm_controller.stability import Thresholds, stability_margins
    from mm_dynamics.state import RobotData, evaluate
    from mm_sim.scenario import load_scenario
    from mm_sim.team.assembly import build_team

    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 12.0   # through the lift into the drive
    sc = load_scenario(ROOT / "config" / "scenarios" / "two_mm_beam.yaml")
    team = build_team(sc)
    every = team.robots[0].control_every
    records = []
    for k in range(int(round(duration / sc.macro_step))):
        if k % every == 0:
            records.append((team.t, [(r.q.copy(), r.eta.copy(), r.eta_dot.copy(), r.u.copy(), r.load.copy())
                                     for r in team.robots]))
        team.step()
        if k % every == 0:
            records[-1] += ([r.u.copy() for r in team.robots],)
    replay = build_team(sc)
    ctrl, robots = replay.controller, replay.robots
    t_ctrl, worst = [], 0.0
    for t, states, u_run in records:
        t0 = time.perf_counter()
        for r, (q, eta, ed, u, load) in zip(robots, states):
            r.set_state(q, eta, ed, u, load)
        us = ctrl(t, [(r.data, r.eta_dot, r.load) for r in robots])
        t_ctrl.append(time.perf_counter() - t0)
        worst = max(worst, max(float(np.abs(a - b).max()) for a, b in zip(us, u_run)))
    mm = robots[0].mm
    data = RobotData(mm)
    static = None
    t_eval, t_marg = [], []
    for t, states, _ in records:
        q, eta, ed, u, load = states[0]
        t0 = time.perf_counter()
        evaluate(mm, data, q, eta)
        t1 = time.perf_counter()
        rep = stability_margins(mm, data, ed, u, load, static=static, thresholds=Thresholds())
        t2 = time.perf_counter()
        static = static or rep
        t_eval.append(t1 - t0)
        t_marg.append(t2 - t1)

    def stats(x):
        x = 1e3 * np.array(x)
        return f"median {np.median(x):6.3f}  p90 {np.percentile(x, 90):6.3f}"

    print(f"two_mm_beam, {duration:g} s, {len(records)} control steps replayed (efforts equal the run's to "
          f"{worst:.1e} N m)")
    print(f"controller per control step [ms] (2 states evaluated + CarryController): {stats(t_ctrl)}   (goal <= 0.8)")
    print(f"margins per robot [ms] (ground reactions and measures)                 : {stats(t_marg)}   (goal <= 0.1)")
    print(f"one full state evaluation [ms] (the monitor's, before the margins)       : {stats(t_eval)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
