"""two_mm_beam through the node graph (``mm launch`` from the command line, separate processes, no recording)
at the default 5 ms exchange, measured in this one run:

- start-up: wall time from starting ``mm launch`` to the object's first macro step (goal ≤ 8 s): the
  launcher builds the start-up once, every node loads its part;
- real-time factor of the stepping (goal ≥ 1.5× without recording) and the exchange-latency distribution (goal
  median ≤ 1 ms, p99 ≤ 3 ms).

Exchange latency = wall time from a robot publishing its exchange record of step n to holding the object's
grasp load of step n: two topic hops plus the object's step (its compute time is printed separately).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DURATION = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0


def main() -> None:
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")}
    mm = Path(sys.executable).parent / "mm"
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        t0 = time.time()
        res = subprocess.run([str(mm), "launch", str(ROOT / "config" / "scenarios" / "two_mm_beam.yaml"), "--duration",
                              str(DURATION), "--run-dir", str(run)], capture_output=True, text=True, env=env)
        if res.returncode != 0:
            sys.exit(f"graph run failed (exit {res.returncode}):\n{res.stdout[-2000:]}{res.stderr[-2000:]}")
        obj = json.loads((run / "object.json").read_text())
        robots = [json.loads((run / f"mm{k}.json").read_text()) for k in (1, 2)]
    print(f"two_mm_beam through the node graph, {DURATION:g} s of sim time, macro step 5 ms, control 200 Hz")
    print(f"  start-up (mm launch started -> first macro step): {obj['first_step_unix_s'] - t0:.2f} s (goal <= 8 s)")
    print(f"  stepping wall time {obj['wall_time_s']:.2f} s -> real-time factor {DURATION / obj['wall_time_s']:.2f}x "
          f"({1e3 * obj['wall_time_s'] / obj['steps']:.2f} ms per macro step)")
    print(f"  object step compute: median {obj['step_compute_ms']['median']:.2f} ms, p99 {obj['step_compute_ms']['p99']:.2f} ms")
    for r in robots:
        lat = r["exchange_latency_ms"]
        print(f"  {r['robot']} exchange latency [ms]: median {lat['median']:.2f}, p90 {lat['p90']:.2f}, "
              f"p99 {lat['p99']:.2f}, max {lat['max']:.2f}; waiting for the controller: median "
              f"{r['effort_wait_ms']['median']:.2f} ms")


if __name__ == "__main__":
    main()
