"""The fixed-step integrator is 4th order (observed rate from a log-log fit)."""

from __future__ import annotations

import numpy as np

from mm_dynamics.integrator import ORDER, integrate


def test_rk4_convergence_order(tricycle_arm):
    mm = tricycle_arm
    q0 = mm.neutral_seed()
    eta0 = np.zeros(mm.n_eta)
    eta0[0], eta0[1] = 0.4, 0.3
    law = lambda t, d: np.r_[0.5 * np.cos(t), -2.0 * (d.q[3] - 0.3 * np.sin(2 * t)) - 0.2 * d.eta[1],
                             0.02 * np.sin(3 * t + np.arange(6))]  # the arm mostly falls under gravity
    T = 0.4
    ref_q, ref_eta, _ = integrate(mm, 0.0, q0, eta0, T, T / 640, law)
    dts = [T / 20, T / 40, T / 80]
    errs = []
    for dt in dts:
        q, eta, _ = integrate(mm, 0.0, q0, eta0, T, dt, law)
        errs.append(np.abs(np.r_[q - ref_q, eta - ref_eta]).max())
    rate = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert abs(rate - ORDER) < 0.3, (errs, rate)


def test_substeps_equal_smaller_steps(tricycle):
    mm = tricycle
    law = lambda t, d: np.array([0.1, -0.1 * (d.q[3] - 0.5) - 0.01 * d.eta[1]])
    a = integrate(mm, 0.0, np.zeros(7), np.zeros(2), 1.0, 0.01, law, substeps=4)
    b = integrate(mm, 0.0, np.zeros(7), np.zeros(2), 1.0, 0.0025, law)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
