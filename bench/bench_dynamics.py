"""Benchmark: reduced forward dynamics vs pin.aba on the Example 1 platform with the 6-DOF arm.

Prints, from one run: the cost of η̇ as an RK4 stage computes it (evaluate the state: S, Ṡη, q_pin, CRBA,
RNEA; then solve eq. 20), its ratio to pin.aba on the same Pinocchio model, a full state evaluation (what the
controller and the margins read) and one RK4 step.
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
    from mm_dynamics.state import RobotData, evaluate

    mm = build_mobile_manipulator(load_robot_spec(ROOT / "config/robots/example1_tricycle_arm.yaml"))
    rng = np.random.default_rng(1)
    q = mm.neutral_seed() + 0.2 * rng.normal(size=mm.n_seed)
    eta = rng.normal(size=mm.n_eta)
    u = rng.normal(size=len(actuator_names(mm)))
    data, scratch = RobotData(mm), RobotData(mm)
    evaluate(mm, data, q, eta)
    v = rng.normal(size=mm.nv)
    tau = rng.normal(size=mm.nv)
    model, pd = mm.model, data.pin
    t_aba = per_call(lambda: pin.aba(model, pd, data.q_pin, v, tau))
    # what one RK4 stage costs: evaluate the state (dynamics level) and solve eq. 20 for η̇
    t_fd = per_call(lambda: forward_dynamics(mm, evaluate(mm, scratch, q, eta, frames=False), u))
    t_full = per_call(lambda: evaluate(mm, scratch, q, eta))
    law = lambda t, d: u  # noqa: E731
    t_step = per_call(lambda: rk4_step(mm, scratch, 0.0, q, eta, 0.001, law), n=500)
    print(f"model: Example 1 tricycle + mm_arm6, nq={mm.nq} nv={mm.nv} n_eta={mm.n_eta}")
    print(f"pin.aba (unconstrained, from Python)          : {t_aba * 1e6:8.2f} us")
    print(f"reduced forward dynamics eta_dot (eq. 20)      : {t_fd * 1e6:8.2f} us  (evaluate + solve)")
    print(f"ratio reduced / aba                            : {t_fd / t_aba:8.2f}   (goal <= 4, stretch 3)")
    print(f"full state evaluation (frames, J, Q, f, g)     : {t_full * 1e6:8.2f} us")
    print(f"RK4 step (4 evaluations + state updates)       : {t_step * 1e6:8.2f} us")
    print(f"real-time factor at dt = 1 ms, one robot       : {1e-3 / t_step:8.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
