"""Benchmark: reduced forward dynamics vs pin.aba on the Example 1 platform with the 6-DOF arm.

Prints, from one run: cost of one full evaluation of η̇ (S, Ṡη, M, h, solve — everything a
step needs), its ratio to pin.aba on the same Pinocchio model, and the cost of one RK4 step.
Run with `make bench`.  Timings are the median of repeated batches (noisy shared machines).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]


def per_call(fn, n=2000, repeats=7):
    fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t0) / n)
    return statistics.median(out)


def main() -> int:
    from mm_dynamics.config import load_robot_spec
    from mm_dynamics.dynamics import actuator_names, forward_dynamics
    from mm_dynamics.integrator import rk4_step
    from mm_dynamics.model import build_mobile_manipulator

    mm = build_mobile_manipulator(load_robot_spec(ROOT / "config/robots/example1_tricycle_arm.yaml"))
    rng = np.random.default_rng(1)
    q = mm.neutral_seed() + 0.2 * rng.normal(size=mm.n_seed)
    eta = rng.normal(size=mm.n_eta)
    u = rng.normal(size=len(actuator_names(mm)))
    qp = mm.pin_configuration(q)
    v = rng.normal(size=mm.nv)
    tau = rng.normal(size=mm.nv)
    model, data = mm.model, mm.data
    t_aba = per_call(lambda: pin.aba(model, data, qp, v, tau))
    t_fd = per_call(lambda: forward_dynamics(mm, q, eta, u))
    law = lambda t, qq, ee: u
    t_step = per_call(lambda: rk4_step(mm, 0.0, q, eta, 0.001, law), n=500)
    print(f"model: Example 1 tricycle + mm_arm6, nq={mm.nq} nv={mm.nv} n_eta={mm.n_eta}")
    print(f"pin.aba (unconstrained, from Python)      : {t_aba * 1e6:8.2f} us")
    print(f"reduced forward dynamics eta_dot (eq. 20)  : {t_fd * 1e6:8.2f} us")
    print(f"ratio reduced / aba                        : {t_fd / t_aba:8.2f}   (goal <= 5)")
    print(f"RK4 step (4 evaluations + state updates)   : {t_step * 1e6:8.2f} us")
    print(f"real-time factor at dt = 1 ms, one robot   : {1e-3 / t_step:8.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
