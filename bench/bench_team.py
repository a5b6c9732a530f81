"""Real-time factors in-process, measured in this one run.

- two_mm_beam_hold (hold) and a scripted lift (0.1 m over 2 s), co-simulation and monolithic reference, at the
  shipped rates (goal: ≥ 5× for the co-simulation);
- two_mm_beam, tipping and four_mm_bale (the carries with the centralized controller and its QP, stability
  margins at every control step, no recording) over their whole tasks (goals: ≥ 3× (stretch 5×), ≥ 2×, ≥ 1.5×
  (stretch 2×));
- start-up: the wall time of a one-step ``mm sim two_mm_beam`` process (numba cache warm), an upper bound of the
  time before its first step (goal ≤ 3 s).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "scenarios" / "two_mm_beam_hold.yaml"


def scenario(task: dict):
    from mm_sim.scenario import load_scenario

    d = yaml.safe_load(SCENARIO.read_text())
    d["object"]["file"] = str((SCENARIO.parent / d["object"]["file"]).resolve())
    for r in d["robots"]:
        r["robot"] = str((SCENARIO.parent / r["robot"]).resolve())
    d["task"] = task
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(yaml.safe_dump(d))
        return load_scenario(path)


def main() -> int:
    from mm_sim.team.assembly import build_team

    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 5.0
    tasks = {"hold": {"type": "hold"}, "lift": {"type": "lift", "height": 0.1, "start": 0.5, "duration": 2.0}}
    print(f"two_mm_beam, {duration:g} s of sim time per run (macro step 5 ms, robot RK4 5 ms, control 200 Hz)")
    print(f"{'task':<6} {'coupling':<11} {'wall [s]':>9} {'real-time factor':>17} {'ms per macro step':>18}")
    for name, task in tasks.items():
        sc = scenario(task)
        for scheme in ("cosim", "monolithic"):
            team = build_team(sc, scheme)
            n = int(round(duration / sc.macro_step))
            t0 = time.perf_counter()
            for _ in range(n):
                team.step()
            wall = time.perf_counter() - t0
            print(f"{name:<6} {scheme:<11} {wall:>9.2f} {duration / wall:>16.2f}x {1e3 * wall / n:>18.3f}")
    from mm_sim.scenario import load_scenario
    from mm_sim.team_runner import run_team

    goals = {"two_mm_beam": "goal >= 3x, stretch 5x", "tipping": "goal >= 2x", "four_mm_bale": "goal >= 1.5x, stretch 2x"}
    for name, goal in goals.items():
        carry = load_scenario(ROOT / "config" / "scenarios" / f"{name}.yaml")
        res = run_team(carry)
        n = int(round(res.duration / carry.macro_step))
        print(f"{'carry':<6} {'cosim':<11} {res.wall_time:>9.2f} {res.duration / res.wall_time:>16.2f}x "
              f"{1e3 * res.wall_time / n:>18.3f}   ({name}, {res.duration:g} s, controller + QP + margins; {goal})")
    mm = Path(sys.executable).with_name("mm")
    scen = ROOT / "config" / "scenarios" / "two_mm_beam.yaml"
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([str(mm), "sim", str(scen), "--duration", "0.005"], check=True, capture_output=True,
                       env={k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"})
        walls.append(time.perf_counter() - t0)
    print(f"start-up: one-step 'mm sim two_mm_beam' process {min(walls):.2f} s (best of 3; median "
          f"{sorted(walls)[1]:.2f} s; goal <= 3 s before the first step)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
