"""Ṡη, J̇η and the seed→Pinocchio velocity map against finite differences on the configuration manifold."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from conftest import ALL_ROBOTS, build, steering_law
from mm_dynamics.dynamics import operational_space
from mm_dynamics.nonholonomic import rolling_constraint_matrix
from mm_dynamics.state import ee_jacobian, evaluated


def _q_pin(mm, q):
    return evaluated(mm, q, np.zeros(mm.n_eta)).q_pin


def _random_state(mm, rng):
    q = mm.neutral_seed() + rng.normal(0, 0.4, mm.n_seed)
    q[:3] = rng.uniform(-2, 2, 3)
    return q, rng.normal(0, 1.0, mm.n_eta)


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_sdot_matches_central_difference(name):
    mm = build(name)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, eta = _random_state(mm, rng)
        d = evaluated(mm, q, eta)
        sd, qd = d.sdot_eta, d.qdot_seed
        eps = 1e-6
        Sp = evaluated(mm, q + eps * qd, eta).S
        Sm = evaluated(mm, q - eps * qd, eta).S
        fd = (Sp - Sm) @ eta / (2 * eps)
        assert np.abs(fd - sd).max() <= 1e-6 * max(1.0, np.abs(sd).max())


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_seed_rates_agree_with_pinocchio_integrate(name):
    """q_pin(q_seed + ε q̇_seed) = pin.integrate(q_pin, ε S η) + O(ε²): K and S describe one motion."""
    mm = build(name)
    rng = np.random.default_rng(12)
    for _ in range(5):
        q, eta = _random_state(mm, rng)
        d = evaluated(mm, q, eta)
        S, qd = d.S, d.qdot_seed
        errs = []
        for eps in (1e-3, 5e-4):
            a = _q_pin(mm, q + eps * qd)
            b = pin.integrate(mm.model, _q_pin(mm, q), eps * (S @ eta))
            errs.append(np.abs(pin.difference(mm.model, b, a)).max())
        assert errs[0] < 1e-4
        assert errs[1] < 0.3 * errs[0] + 1e-12  # second order: halving ε quarters the error


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_null_space_of_pinocchio_constraints(name):
    mm = build(name)
    rng = np.random.default_rng(13)
    for _ in range(5):
        q, eta = _random_state(mm, rng)
        d = evaluated(mm, q, eta)
        S = d.S
        A = rolling_constraint_matrix(mm, d)
        assert np.abs(A @ S).max() < 1e-12
        # steering linkages (holonomic, φ^{w_j} = φ^{w_j}(φ)): β̇_i / β'_i = β̇_j / β'_j within a group
        steer = [steering_law(wi, q[3 + wi.group]) if wi.group >= 0 else (0.0, 0.0, 0.0) for wi in mm.wheels]
        link = []
        for g in range(mm.n_groups):
            members = [(k, wi) for k, wi in enumerate(mm.wheels) if wi.group == g]
            for (k0, w0), (k1, w1) in zip(members, members[1:]):
                row = np.zeros(mm.nv)
                row[w0.steer_v] = 1.0 / steer[k0][1]
                row[w1.steer_v] = -1.0 / steer[k1][1]
                link.append(row)
        full = np.vstack([A] + link) if link else A
        assert np.abs(full @ S).max() < 1e-12
        # S spans the whole null space: rank(A, linkage) + rank(S) = nv
        assert np.linalg.matrix_rank(full, 1e-9) + np.linalg.matrix_rank(S, 1e-9) == mm.nv


def test_jdot_matches_central_difference(tricycle_arm):
    mm = tricycle_arm
    rng = np.random.default_rng(14)
    for _ in range(5):
        q, eta = _random_state(mm, rng)
        d = evaluated(mm, q, eta)
        osd = operational_space(mm, d)
        qd = d.qdot_seed
        eps = 1e-6

        def J_at(qq):
            dq = evaluated(mm, qq, eta)
            return ee_jacobian(mm, dq) @ dq.S

        fd = (J_at(q + eps * qd) - J_at(q - eps * qd)) @ eta / (2 * eps)
        # J̇η as defined here is d/dt(J η) at fixed η = classical ee acceleration at η̇ = 0
        assert np.abs(fd - osd.Jdot_eta).max() <= 1e-6 * max(1.0, np.abs(fd).max())


@pytest.mark.parametrize("name", ["example1_tricycle", "ackermann4", "diff_drive_castor"])
def test_seed_eq1_with_corrected_sign(name):
    """Tanner 2001 eq. (1), sign corrected (docs/equations.md, errata), holds for every fixed/steered wheel:
    θ̇ (ℓ_y sin φ^w + ℓ_x cos φ^w) = u₁ sin(φ^w + θ) − u₂ cos(φ^w + θ), u = mass-center velocity in world."""
    mm = build(name)
    rng = np.random.default_rng(15)
    for _ in range(10):
        q, eta = _random_state(mm, rng)
        d = evaluated(mm, q, eta)
        qd = d.qdot_seed
        u1, u2, thdot = qd[0], qd[1], qd[2]
        for k, wi in enumerate(mm.wheels):
            if wi.spec.kind == "castor":
                continue
            b = d.q_pin[wi.steer_q] if wi.group >= 0 else wi.spec.heading
            lx, ly = wi.spec.position
            lhs = thdot * (ly * np.sin(b) + lx * np.cos(b))
            rhs = u1 * np.sin(b + q[2]) - u2 * np.cos(b + q[2])
            assert abs(lhs - rhs) < 1e-12 * max(1.0, abs(rhs))
