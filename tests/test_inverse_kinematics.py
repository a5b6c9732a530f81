"""Arm IK that sets up grasps: reachable frames are hit exactly, unreachable ones are reported."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from conftest import build
from mm_dynamics.inverse_kinematics import UnreachableGrasp, solve_arm_ik
from mm_dynamics.state import evaluated


def _ee(mm, q):
    qp = evaluated(mm, q, np.zeros(mm.n_eta)).q_pin
    data = mm.model.createData()
    pin.forwardKinematics(mm.model, data, qp)
    pin.updateFramePlacement(mm.model, data, mm.ee_frame)
    return data.oMf[mm.ee_frame].copy()


def test_reaches_a_frame_generated_by_another_posture():
    mm = build("field_carrier")
    rng = np.random.default_rng(41)
    for _ in range(5):
        q_goal = mm.neutral_seed()
        q_goal[:3] = rng.uniform(-2, 2, 3)
        q_goal[mm.seed_arm0:] += rng.uniform(-0.4, 0.4, mm.n_arm)
        target = _ee(mm, q_goal)
        q0 = q_goal.copy()
        q0[mm.seed_arm0:] = mm.neutral_seed()[mm.seed_arm0:]
        q = solve_arm_ik(mm, q0, target)
        assert np.linalg.norm(pin.log6(_ee(mm, q).actInv(target)).vector) < 1e-9
        np.testing.assert_array_equal(q[:mm.seed_arm0], q0[:mm.seed_arm0])  # the platform did not move


def test_out_of_reach_is_reported():
    mm = build("field_carrier")
    q0 = mm.neutral_seed()
    far = pin.SE3(np.eye(3), np.array([3.0, 0.0, 0.8]))  # 3 m ahead: the arm reaches ~0.85 m
    with pytest.raises(UnreachableGrasp, match=r"stays [0-9.]+ m"):
        solve_arm_ik(mm, q0, far)
