"""Real-time factor of two_mm_beam in-process (issue 4 speed goal: ≥ 5× for the co-simulation).

Runs the shipped scenario (hold) and a scripted lift (0.1 m over 2 s), co-simulation and monolithic
reference, at the shipped rates; prints sim time / wall time of each, measured in this one run.
"""

from __future__ import annotations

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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
