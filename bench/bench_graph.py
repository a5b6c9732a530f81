"""two_mm_beam through the node graph (``mm launch``, separate processes, no recording) at the default 5 ms
exchange: real-time factor of the stepping and the exchange-latency distribution, measured in this one run
(goal: ≥ 1× real time).

Exchange latency = wall time from a robot publishing its exchange record of step n to holding the object's
grasp load of step n: two topic hops plus the object's step (its compute time is printed separately).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DURATION = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0


def main() -> None:
    from mm_sim.launch import launch

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    with tempfile.TemporaryDirectory() as tmp:
        res = launch(ROOT / "config" / "scenarios" / "two_mm_beam.yaml", DURATION, run_dir=Path(tmp) / "run", quiet=True)
        if res.code != 0:
            sys.exit(f"graph run failed (exit {res.code}); logs in {res.run_dir}")
        obj = json.loads((res.run_dir / "object.json").read_text())
        robots = [json.loads((res.run_dir / f"mm{k}.json").read_text()) for k in (1, 2)]
    print(f"two_mm_beam through the node graph, {DURATION:g} s of sim time, macro step 5 ms, control 200 Hz")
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
