"""Lossless runs: kinetic energy − input work, and ‖A(q) v‖ at every step (A from Pinocchio)."""

from __future__ import annotations

import numpy as np
import pytest

from mm_dynamics.dynamics import kinetic_energy
from mm_dynamics.integrator import rk4_step
from mm_dynamics.nonholonomic import rolling_constraint_matrix, velocity_maps


def _example1_law(phi_ref):
    return lambda t, q, eta: np.array([0.1, -0.1 * (q[3] - phi_ref(t)) - 0.01 * eta[1]])


@pytest.mark.parametrize("phi_ref", [lambda t: np.pi / 6, lambda t: np.pi / 7 * np.sin(t)], ids=["circle", "sine"])
def test_example1_60s_energy_and_constraints(tricycle, phi_ref):
    mm = tricycle
    law = _example1_law(phi_ref)
    q, eta = np.zeros(mm.n_seed), np.zeros(mm.n_eta)
    dt, work, worst = 0.002, 0.0, 0.0
    for k in range(30000):
        q, eta, dw = rk4_step(mm, k * dt, q, eta, dt, law)
        work += dw
        S, _, _ = velocity_maps(mm, q, eta)
        worst = max(worst, np.abs(rolling_constraint_matrix(mm, mm.pin_configuration(q)) @ (S @ eta)).max())
    energy = kinetic_energy(mm, q, eta)
    assert energy > 1.0  # the robot accelerated for a minute
    assert abs(energy - work) <= 1e-6 * energy
    assert worst <= 1e-9


@pytest.mark.parametrize("name", ["diff_drive_castor", "ackermann4", "example1_tricycle_arm"])
def test_other_platforms_energy_and_constraints(name):
    from conftest import build

    mm = build(name)
    from mm_dynamics.dynamics import actuator_names

    rng = np.random.default_rng(7)
    names = actuator_names(mm)
    n_u = len(names)
    # drive and arm torques ~0.5 N m; steering torques small (the steering inertia is tiny)
    amp = rng.normal(0, 0.5, n_u) * np.array([0.1 if n.endswith("_steer") else 1.0 for n in names])
    law = lambda t, q, eta: amp * np.sin(0.7 * t + np.arange(n_u)) - 0.05 * np.r_[np.zeros(n_u - mm.n_arm), eta[mm.eta_arm0:]]
    q = mm.neutral_seed()
    eta = np.zeros(mm.n_eta)
    eta[0] = 0.3
    e0 = kinetic_energy(mm, q, eta)
    dt, work, worst = 0.002, 0.0, 0.0
    for k in range(2500):
        q, eta, dw = rk4_step(mm, k * dt, q, eta, dt, law)
        work += dw
        S, _, _ = velocity_maps(mm, q, eta)
        worst = max(worst, np.abs(rolling_constraint_matrix(mm, mm.pin_configuration(q)) @ (S @ eta)).max())
    # gravity does work on the arm: compare total mechanical energy change with input work
    import pinocchio as pin

    def mech(q, eta):
        qp = mm.pin_configuration(q)
        return kinetic_energy(mm, q, eta) + pin.computePotentialEnergy(mm.model, mm.data, qp)

    e_start = e0 + pin.computePotentialEnergy(mm.model, mm.data, mm.pin_configuration(mm.neutral_seed()))
    scale = max(abs(work), abs(kinetic_energy(mm, q, eta)), 1.0)
    assert abs((mech(q, eta) - e_start) - work) <= 1e-6 * scale
    assert worst <= 1e-9
