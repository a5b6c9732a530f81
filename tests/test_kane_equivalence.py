"""Pinocchio-based reduced dynamics (eq. 20) vs an independent sympy KanesMethod derivation.

The reference (tests/reference/kane_example1.py) imports nothing from mm_dynamics.
Mapping: our η = [ξ, φ̇] with ξ = r ṡ₁ (front rolling speed); the reference's
independent speeds are [ṡ₁, φ̇].  Both use q = [x, y, θ, φ, s₁, s₂, s₃].
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from mm_dynamics.dynamics import forward_dynamics
from mm_dynamics.state import evaluated
from reference import kane_example1 as kane

R = 0.15


def test_eta_dot_matches_kane_at_random_states(tricycle):
    rng = np.random.default_rng(2235)
    for _ in range(20):
        q = rng.uniform(-3, 3, 7)
        q[3] = rng.uniform(-1.2, 1.2)
        w1, phidot = rng.normal(0, 3, 2)
        tau_d, tau_s = rng.normal(0, 1, 2)
        qdot_ref, uind_dot_ref, _ = kane.rhs(q, np.array([w1, phidot]), tau_d, tau_s)
        qd, eta_dot = forward_dynamics(tricycle, evaluated(tricycle, q, np.array([R * w1, phidot])),
                                       np.array([tau_d, tau_s]))
        np.testing.assert_allclose(qd, qdot_ref, rtol=0, atol=1e-9 * max(1, np.abs(qdot_ref).max()))
        got = np.array([eta_dot[0] / R, eta_dot[1]])
        np.testing.assert_allclose(got, uind_dot_ref, rtol=0, atol=1e-9 * max(1, np.abs(uind_dot_ref).max()))


def _steer_law(phi_ref):
    return lambda t, phi, phidot: -0.1 * (phi - phi_ref(t)) - 0.01 * phidot


def test_trajectories_match_kane_over_20s(tricycle):
    for phi_ref in (lambda t: np.pi / 6, lambda t: np.pi / 7 * np.sin(t)):
        law = _steer_law(phi_ref)

        def ours(t, y):
            q, eta = y[:7], y[7:]
            u = np.array([0.1, law(t, q[3], eta[1])])
            qd, ed = forward_dynamics(tricycle, evaluated(tricycle, q, eta), u)
            return np.concatenate([qd, ed])

        def ref(t, y):
            q, ui = y[:7], y[7:]
            qd, uid, _ = kane.rhs(q, ui, 0.1, law(t, q[3], ui[1]))
            return np.concatenate([qd, uid])

        t_eval = np.linspace(0, 20, 201)
        a = solve_ivp(ours, (0, 20), np.zeros(9), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval)
        b = solve_ivp(ref, (0, 20), np.zeros(9), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval)
        assert a.success and b.success
        assert np.abs(a.y[:7] - b.y[:7]).max() < 1e-6
        assert np.abs(a.y[7] / R - b.y[7]).max() < 1e-6
        assert np.abs(a.y[:2, -1]).max() > 0.1  # it really moved
