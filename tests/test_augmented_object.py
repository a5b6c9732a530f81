"""Augmented-object model, Tanner 2001 eq. (23): checks against an independently assembled rigid system."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from conftest import CONFIG, build
from mm_controller.augmented import augmented_object_model
from mm_dynamics.dynamics import operational_space
from mm_dynamics.state import evaluated
from mm_object_fem.config import GraspRegion, load_object_spec
from mm_object_fem.grasp import condensed_at_grasps
from mm_object_fem.model import build_object


def test_single_robot_holding_the_bale_is_khatibs_augmented_object():
    """Λ⊕ = M0 + Λ_robot equals the operational-space inertia of the robot with the (rigidly moving)
    bale merged into its end-effector link — a second model assembled in Pinocchio."""
    spec = load_object_spec(CONFIG / "objects" / "bale.yaml")
    grasp = (0.6, 0.0, 0.0)  # center of the +x face
    obj = build_object(replace(spec, grasps=(GraspRegion("g", grasp, 0.12),)))
    cond = condensed_at_grasps(obj)

    mm = build("example1_tricycle_arm")
    q = mm.neutral_seed()
    eta = np.zeros(mm.n_eta)
    d = evaluated(mm, q, eta)
    osp = operational_space(mm, d)
    qp = d.q_pin
    data = mm.model.createData()
    pin.forwardKinematics(mm.model, data, qp)
    pin.updateFramePlacements(mm.model, data)
    R_ee = data.oMf[mm.ee_frame].rotation
    # the bale as a rigid body, closed form, placed with its grasp point at the end effector
    m = obj.total_mass()
    a, b, c = 1.2, 0.8, 0.6
    I_c = np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * m / 12.0
    lever_world = -np.array(grasp)  # bale center relative to the grasp point, world axes
    Y_ee = pin.Inertia(m, R_ee.T @ lever_world, R_ee.T @ I_c @ R_ee)
    merged = build("example1_tricycle_arm")
    frame = merged.model.frames[merged.ee_frame]
    merged.model.inertias[frame.parentJoint] += frame.placement.act(Y_ee)
    expected = operational_space(merged, evaluated(merged, q, eta)).Lambda  # its data is created after the merge

    aug = augmented_object_model(cond.M0, cond.C0, cond.K0, np.array([grasp]), np.eye(3)[None],
                                 np.array([grasp]), np.eye(3)[None], np.zeros(6),
                                 [(osp.Lambda, osp.mu, osp.nu, np.zeros(6))])
    np.testing.assert_allclose(aug.Lambda, expected, rtol=1e-8, atol=1e-8 * np.abs(expected).max())
    assert abs(expected[2, 2] - osp.Lambda[2, 2] - m) < 1e-6 * m  # the bale's mass is really in there


def test_rigid_motion_of_the_grasps_gives_no_elastic_term():
    """90° rotation about an arbitrary axis + 10 m translation of both grasps: ν⊕ = 0, Λ⊕ rotates with it."""
    obj = build_object(load_object_spec(CONFIG / "objects" / "polymer_beam.yaml"))
    cond = condensed_at_grasps(obj)
    p_ref = np.array([g.point for g in obj.spec.grasps])
    R_ref = np.tile(np.eye(3), (2, 1, 1))
    axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
    Rq = pin.exp3(0.5 * np.pi * axis)
    p = p_ref @ Rq.T + np.array([10.0, -3.0, 1.0])
    none = [(np.zeros((6, 6)), np.zeros(6), np.zeros(6), np.zeros(6))] * 2
    aug = augmented_object_model(cond.M0, cond.C0, cond.K0, p_ref, R_ref, p, np.stack([Rq, Rq]), np.zeros(12), none)
    assert np.abs(aug.nu).max() < 1e-9 * np.abs(cond.K0).max() * 1e-3
    Rbar = np.kron(np.eye(4), Rq)
    np.testing.assert_allclose(aug.Lambda, Rbar @ cond.M0 @ Rbar.T, atol=1e-12 * np.abs(cond.M0).max())
    # a deformation does produce the elastic term: lift one grasp by 1 mm in the rotated frame
    p2 = p.copy()
    p2[1] += Rq @ np.array([0.0, 0.0, 1e-3])
    aug2 = augmented_object_model(cond.M0, cond.C0, cond.K0, p_ref, R_ref, p2, np.stack([Rq, Rq]), np.zeros(12), none)
    dP = np.zeros(12)
    dP[8] = 1e-3  # grasp 2, z in the object frame
    # the co-rotated origin moves with the mean grasp position; that uniform translation costs no force
    np.testing.assert_allclose(aug2.nu, Rbar @ cond.K0 @ dP, rtol=0, atol=1e-8 * np.abs(cond.K0 @ dP).max())
