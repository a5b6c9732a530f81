"""The team platforms (field carrier and its differential-drive and Ackermann variants)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from conftest import build
from mm_dynamics.dynamics import actuator_names, forward_dynamics, wheel_ground_reactions
from mm_dynamics.state import evaluated

CARRIERS = ["field_carrier", "field_carrier_diff", "field_carrier_ackermann"]


@pytest.mark.parametrize("name", CARRIERS)
def test_carrier_geometry_and_static_support(name):
    mm = build(name)
    assert mm.spec.platform.friction == 0.6 and mm.n_arm == 6
    q = mm.neutral_seed()
    eta = np.zeros(mm.n_eta)
    d = evaluated(mm, q, eta)
    qp = d.q_pin
    data = mm.model.createData()
    pin.forwardKinematics(mm.model, data, qp)
    pin.updateFramePlacements(mm.model, data)
    assert abs(data.oMf[mm.mount_frame].translation[2] - 0.5) < 1e-12  # arm mount 0.5 m above ground
    # hold the arm against gravity: the robot stays at rest and the wheels carry the whole weight
    G = pin.computeGeneralizedGravity(mm.model, data, qp)
    u = np.zeros(len(actuator_names(mm)))
    u[len(u) - mm.n_arm:] = G[mm.arm_v0:]
    _, eta_dot = forward_dynamics(mm, d, u)
    assert np.abs(eta_dot).max() < 1e-9
    gr = wheel_ground_reactions(mm, d, eta_dot, u)
    weight = pin.computeTotalMass(mm.model) * 9.81
    assert abs(gr.normal.sum() - weight) < 1e-9 * weight
    assert np.all(gr.normal > 0.05 * weight / len(gr.normal))  # every wheel carries load
