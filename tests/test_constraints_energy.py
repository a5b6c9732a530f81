"""Lossless runs: energy − input work, and ‖A(q) v‖ at every step (A from Pinocchio Jacobians)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from conftest import build
from mm_dynamics.dynamics import actuator_names, kinetic_energy
from mm_dynamics.integrator import rk4_step
from mm_dynamics.nonholonomic import rolling_constraint_matrix
from mm_dynamics.state import RobotData, evaluate, evaluated


def _run_checked(mm, q, eta, law, dt, steps):
    """RK4 run; returns final (q, η), actuator work [J] and the worst ‖A(q) v‖ over all steps."""
    work, worst = 0.0, 0.0
    scratch, data = RobotData(mm), RobotData(mm)
    for k in range(steps):
        q, eta, dw = rk4_step(mm, scratch, k * dt, q, eta, dt, law)
        work += dw
        evaluate(mm, data, q, eta)
        worst = max(worst, np.abs(rolling_constraint_matrix(mm, data) @ (data.S @ eta)).max())
    return q, eta, work, worst


@pytest.mark.parametrize("phi_ref", [lambda t: np.pi / 6, lambda t: np.pi / 7 * np.sin(t)], ids=["circle", "sine"])
def test_example1_60s_energy_and_constraints(tricycle, phi_ref):
    law = lambda t, d: np.array([0.1, -0.1 * (d.q[3] - phi_ref(t)) - 0.01 * d.eta[1]])
    q, eta, work, worst = _run_checked(tricycle, np.zeros(7), np.zeros(2), law, 0.002, 30000)
    energy = kinetic_energy(tricycle, evaluated(tricycle, q, eta))
    assert energy > 1.0  # the robot accelerated for a minute
    assert abs(energy - work) <= 1e-6 * energy
    assert worst <= 1e-9


@pytest.mark.parametrize("name", ["diff_drive_castor", "ackermann4", "example1_tricycle_arm"])
def test_other_platforms_energy_and_constraints(name):
    """Mechanical energy (kinetic + gravity potential of the arm) changes by the actuator work."""
    mm = build(name)
    rng = np.random.default_rng(7)
    names = actuator_names(mm)
    n_u = len(names)
    # drive and arm torques ~0.5 N m; steering torques small (the steering inertia is tiny)
    amp = rng.normal(0, 0.5, n_u) * np.array([0.1 if n.endswith("_steer") else 1.0 for n in names])
    damping = np.zeros(n_u)
    law = lambda t, d: amp * np.sin(0.7 * t + np.arange(n_u)) - 0.05 * np.r_[damping[:n_u - mm.n_arm],
                                                                              d.eta[mm.eta_arm0:]]
    q0, eta0 = mm.neutral_seed(), np.zeros(mm.n_eta)
    eta0[0] = 0.3

    def mechanical(q, eta):
        d = evaluated(mm, q, eta)
        return kinetic_energy(mm, d) + pin.computePotentialEnergy(mm.model, mm.model.createData(), d.q_pin)

    q, eta, work, worst = _run_checked(mm, q0, eta0, law, 0.002, 2500)
    scale = max(abs(work), kinetic_energy(mm, evaluated(mm, q, eta)), 1.0)
    assert abs((mechanical(q, eta) - mechanical(q0, eta0)) - work) <= 1e-6 * scale
    assert worst <= 1e-9
