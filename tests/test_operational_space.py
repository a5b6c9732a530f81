"""Operational-space dynamics, Tanner 2001 eq. (21)."""

from __future__ import annotations

import numpy as np

from mm_dynamics.dynamics import actuator_names, forward_dynamics, operational_space, reduced_dynamics
from mm_dynamics.state import evaluated


def _states(mm, rng, n=10):
    for _ in range(n):
        q = mm.neutral_seed() + rng.normal(0, 0.3, mm.n_seed)
        yield q, rng.normal(0, 1, mm.n_eta)


def test_lambda_inverse_is_j_qinv_jt(tricycle_arm):
    mm = tricycle_arm
    rng = np.random.default_rng(21)
    for q, eta in _states(mm, rng):
        d = evaluated(mm, q, eta)
        osd = operational_space(mm, d)
        Q = reduced_dynamics(mm, d).Q
        lam_inv = osd.J @ np.linalg.inv(Q) @ osd.J.T
        np.testing.assert_allclose(osd.Lambda @ lam_inv, np.eye(6), atol=1e-8)
        assert np.all(np.linalg.eigvalsh(osd.Lambda) > 0)
        # J̄ is a generalized inverse of J: J J̄ = I
        np.testing.assert_allclose(osd.J @ osd.Jbar, np.eye(6), atol=1e-8)


def test_ee_acceleration_from_forward_dynamics(tricycle_arm):
    mm = tricycle_arm
    rng = np.random.default_rng(22)
    n_u = len(actuator_names(mm))
    for q, eta in _states(mm, rng):
        d = evaluated(mm, q, eta)
        osd = operational_space(mm, d)
        F = rng.normal(0, 20, 6)
        u = rng.normal(0, 5, n_u)
        _, eta_dot = forward_dynamics(mm, d, u, F)
        pdd = osd.J @ eta_dot + osd.Jdot_eta
        # Λ p̈ + μ + ν = F_actuators + F_load: valid for the part of η̇ J sees
        expected = np.linalg.solve(osd.Lambda, osd.actuator_force(mm, u) + F - osd.mu - osd.nu)
        # with redundancy the null-space motion does not reach p̈ only when actuation is dynamically
        # consistent; for a pure ee load (u = 0) the identity is exact:
        _, eta_dot0 = forward_dynamics(mm, d, np.zeros(n_u), F)
        pdd0 = osd.J @ eta_dot0 + osd.Jdot_eta
        np.testing.assert_allclose(pdd0, np.linalg.solve(osd.Lambda, F - osd.mu - osd.nu),
                                   rtol=1e-9, atol=1e-9 * np.abs(pdd0).max())
        # and with actuation, p̈ = J Q⁻¹(Bτ − ...) = Λ⁻¹(F + J̄ᵀBτ − μ − ν) + J Q⁻¹ (I − J̄ J)ᵀ... which
        # vanishes because J Q⁻¹ (I − J̄ J)ᵀ = J Q⁻¹ − J Q⁻¹ Jᵀ Λ J Q⁻¹ = 0: the identity holds for any u.
        np.testing.assert_allclose(pdd, expected, rtol=1e-9, atol=1e-9 * np.abs(pdd).max())
