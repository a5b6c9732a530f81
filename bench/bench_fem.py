"""Benchmark: the object's generalized-α step, measured in this one run.

1. The polymer beam of two_mm_beam with its grasps attached (the co-simulation's object side), over the first
   2 s of the carry: median step and grasp resynchronization (goal: step ≤ 0.3 ms).
2. Tetrahedral boxes of the bale material from ~1k to ~43k DOF held at two grasp regions, in motion under
   gravity (so Newton really iterates), dt = 5 ms: DOF, median step over steps 4-23 (the lift starting: more
   Newton iterations) and over steps 44-83 (steady), the fitted slope of log(time) vs log(DOF) (goal ≤ 1.35) and
   the steady step at 945 DOF (goal ≤ 1.5 ms).  ``BEFORE`` holds the steps 4-23 medians measured on this machine
   before the compiled element kernels (numpy elements, 2026-12-17): every size should be faster.
"""

from __future__ import annotations

import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BEFORE = {720: 3.8, 2457: 12.0, 7410: 58.6, 20412: 277.0, 43470: 670.0}   # ms per step, numpy elements


def beam_attached() -> None:
    from mm_sim.scenario import load_scenario
    from mm_sim.team.assembly import build_team

    team = build_team(load_scenario(ROOT / "config" / "scenarios" / "two_mm_beam.yaml"))
    ga = team.object.integrator
    times: dict[str, list[float]] = {"step": [], "resync_grasps": []}
    for key in times:
        fn = getattr(ga, key)

        def timed(*a, fn=fn, key=key, **k):
            t0 = time.perf_counter()
            out = fn(*a, **k)
            times[key].append(time.perf_counter() - t0)
            return out
        setattr(ga, key, timed)
    iters = []
    for _ in range(400):
        team.step()
        iters.append(team.object.iterations)
    print(f"beam (polymer_beam, {ga.obj.ndof} DOF, 2 grasps attached, two_mm_beam 0-2 s): step "
          f"{statistics.median(times['step']) * 1e3:.3f} ms median (goal <= 0.3 ms), resync "
          f"{statistics.median(times['resync_grasps']) * 1e3:.3f} ms, Newton iterations "
          f"{statistics.mean(iters):.2f} mean, factorizations {ga.factorizations}", flush=True)


def main() -> int:
    beam_attached()
    from mm_object_fem.config import GraspRegion, MeshSpec, load_object_spec
    from mm_object_fem.dynamics import GeneralizedAlpha, GraspMotion
    from mm_object_fem.model import build_object

    base = load_object_spec(ROOT / "config/objects/bale.yaml")
    rows = []
    for div in [(7, 5, 4), (8, 6, 4), (12, 8, 6), (18, 12, 9), (26, 17, 13), (34, 22, 17)]:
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

        def timed(n):
            nonlocal s
            times, iters = [], []
            for _ in range(n):
                t0 = time.perf_counter()
                s, info = ga.step(s, grasps)
                times.append(time.perf_counter() - t0)
                iters.append(info.iterations)
            return statistics.median(times), statistics.median(iters)
        t_start, it_start = timed(20 if obj.ndof < 20000 else 8)      # steps 4-23: the window of BEFORE
        steady = ""
        if obj.ndof < 20000:                                         # steps 44-83: the lift under way
            timed(20)
            t_steady, it_steady = timed(40)
            steady = f"  steady {t_steady * 1e3:7.2f} ms ({it_steady:.0f} iterations)"
            if obj.ndof == 945:
                t945 = t_steady
        rows.append((obj.ndof, t_start))
        before = BEFORE.get(obj.ndof)
        vs = f"  before {before:6.1f} ms ({before / (t_start * 1e3):.2f}x faster now)" if before else ""
        print(f"{obj.ndof:7d} DOF  step {t_start * 1e3:8.2f} ms ({it_start:.0f} Newton iterations){vs}{steady}",
              flush=True)
    dof = np.array([r[0] for r in rows], float)
    t = np.array([r[1] for r in rows])
    slope = np.polyfit(np.log(dof), np.log(t), 1)[0]
    print(f"log-log slope {slope:.2f} (goal <= 1.35); steady step at 945 DOF {t945 * 1e3:.2f} ms (goal <= 1.5 ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
