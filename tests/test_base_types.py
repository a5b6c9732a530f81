"""Base types built from wheel configs: differential drive (Moshayedi 2022 §2.1), Ackermann (§2.6)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from conftest import steering_law
from mm_dynamics.state import evaluated


def test_differential_drive_follows_icc_arc(diff_drive):
    """Prescribed constant wheel speeds (kinematic): the axle midpoint moves on the exact ICC arc,
    Moshayedi 2022 eqs. (8), (13), (15), (16) with L the wheel separation (eqs. 7–12 print 1 for L)."""
    mm = diff_drive
    L, x_axle = 0.5, -0.1
    for v_r, v_l in [(0.6, 0.4), (0.3, -0.2), (-0.5, 0.1)]:
        eta = np.array([v_r, v_l])
        q0 = np.zeros(mm.n_seed)
        q0[:3] = [0.3, -0.2, 0.7]
        q0[3] = np.pi  # castor trailing behind its swivel
        sol = solve_ivp(lambda t, q: evaluated(mm, q, eta).qdot_seed, (0, 10), q0, method="DOP853",
                        rtol=1e-13, atol=1e-13, dense_output=True)
        omega = (v_r - v_l) / L
        R = 0.5 * L * (v_r + v_l) / (v_r - v_l)
        th0 = q0[2]
        p0 = q0[:2] + x_axle * np.array([np.cos(th0), np.sin(th0)])
        icc = p0 + R * np.array([-np.sin(th0), np.cos(th0)])                      # eq. (15)
        for t in np.linspace(0, 10, 11):
            q = sol.sol(t)
            p = q[:2] + x_axle * np.array([np.cos(q[2]), np.sin(q[2])])
            c, s = np.cos(omega * t), np.sin(omega * t)
            expect = np.array([[c, -s], [s, c]]) @ (p0 - icc) + icc                  # eq. (16)
            assert np.abs(p - expect).max() < 1e-8
            assert abs(q[2] - (th0 + omega * t)) < 1e-8                              # eq. (10)
            # wheels roll without slip: spin angle = distance / r
            assert abs(q[4] * 0.1 - v_r * t) < 1e-8 and abs(q[5] * 0.1 - v_l * t) < 1e-8


def test_ackermann_wheel_angles(ackermann):
    mm = ackermann
    d, l = 0.7, 0.9
    for phi in [0.05, 0.3, 0.6, -0.4]:
        q = np.zeros(mm.n_seed)
        q[3] = phi
        steer = [steering_law(wi, phi) if wi.group >= 0 else (0.0, 0.0, 0.0) for wi in mm.wheels]
        left, right = steer[0][0], steer[1][0]
        inner, outer = (left, right) if phi > 0 else (right, left)
        assert abs(abs(1 / np.tan(outer) - 1 / np.tan(inner)) - d / l) < 1e-12   # Moshayedi 2022 eq. (143)
        assert abs(inner) > abs(outer)
        # all four wheel axles meet at one point (no lateral skid): twist from S has one ICR
        data = evaluated(mm, q, np.array([1.0, 0.0]))
        S = data.S
        vx, vy, w = S[:3, 0]
        icr = np.array([-vy / w, vx / w])
        for k, wi in enumerate(mm.wheels):
            beta = steer[k][0] if wi.group >= 0 else 0.0
            if wi.group >= 0:
                assert data.q_pin[wi.steer_q] == beta  # the configuration's steered angle is the law's
            rel = icr - np.array(wi.spec.position)
            assert abs(rel @ np.array([np.cos(beta), np.sin(beta)])) < 1e-9  # ICR on the axle line
