"""Benchmark: generalized-α step cost of tetrahedral objects from ~1k to ~50k DOF, and the log-log slope.

A box of the bale material held at two grasp regions, in motion under gravity (so Newton really
iterates), dt = 5 ms.  Prints DOF, median step time and the fitted slope of log(time) vs log(DOF).
Goals: 1k-DOF step ≤ 2 ms, slope ≤ 1.35.
"""

from __future__ import annotations

import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from mm_object_fem.config import GraspRegion, MeshSpec, load_object_spec
    from mm_object_fem.dynamics import GeneralizedAlpha, GraspMotion
    from mm_object_fem.model import build_object

    base = load_object_spec(ROOT / "config/objects/bale.yaml")
    rows = []
    for div in [(7, 5, 4), (12, 8, 6), (18, 12, 9), (26, 17, 13), (34, 22, 17)]:
        size = base.mesh.params["size"]
        spec = replace(base, mesh=MeshSpec("box", {"size": size, "divisions": div}),
                       grasps=(GraspRegion("a", (-size[0] / 2, 0.0, 0.0), 0.15),
                               GraspRegion("b", (size[0] / 2, 0.0, 0.0), 0.15)))
        obj = build_object(spec)
        ga = GeneralizedAlpha(obj, 0.005, grasped=("a", "b"))

        def grasps(t, size=size):
            w = 2 * np.pi  # lift 0.05 (1 − cos ωt) m: starts at rest
            out = {}
            for n, x0 in (("a", -size[0] / 2), ("b", size[0] / 2)):
                out[n] = GraspMotion(np.array([x0, 0.0, 0.05 * (1 - np.cos(w * t))]), np.eye(3),
                                     np.array([0, 0, 0.05 * w * np.sin(w * t)]), np.zeros(3),
                                     np.array([0, 0, 0.05 * w * w * np.cos(w * t)]), np.zeros(3))
            return out

        s = ga.initial_state(grasps=grasps)
        for _ in range(3):
            s, _ = ga.step(s, grasps)
        times, iters = [], []
        n_steps = 20 if obj.ndof < 20000 else 8
        for _ in range(n_steps):
            t0 = time.perf_counter()
            s, info = ga.step(s, grasps)
            times.append(time.perf_counter() - t0)
            iters.append(info.iterations)
        rows.append((obj.ndof, statistics.median(times), statistics.median(iters), ga.factorizations))
        print(f"{obj.ndof:7d} DOF  step {statistics.median(times) * 1e3:8.2f} ms  "
              f"Newton iterations {statistics.median(iters):.0f}  factorizations so far {ga.factorizations}",
              flush=True)
    dof = np.array([r[0] for r in rows], float)
    t = np.array([r[1] for r in rows])
    slope = np.polyfit(np.log(dof), np.log(t), 1)[0]
    t1k = np.exp(np.polyval(np.polyfit(np.log(dof), np.log(t), 1), np.log(1000.0)))
    print(f"log-log slope {slope:.2f} (goal <= 1.35); step at 1k DOF (fit) {t1k * 1e3:.2f} ms (goal <= 2 ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
