"""Mount wrench F^mm, T^mm (Tanner 2001 eqs. 6–10) and wheel ground reactions (§5 inputs)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from mm_dynamics.dynamics import (actuator_names, forward_dynamics, mount_wrench,
                                  wheel_ground_reactions)
from mm_dynamics.state import evaluated

G = 9.81


def _at(point, force, moment_origin_free, p):
    """A force applied at ``point`` as [f; moment about p]."""
    return np.r_[force, moment_origin_free + np.cross(point - p, force)]


def test_mount_wrench_closes_platform_newton_euler_in_motion(tricycle_arm):
    """Platform (body without arm link 0, wheels, massless forks): Σ inertial = gravity + contacts + mount."""
    mm = tricycle_arm
    model = mm.model
    data = model.createData()
    rng = np.random.default_rng(31)
    n_u = len(actuator_names(mm))
    for _ in range(8):
        q = mm.neutral_seed() + rng.normal(0, 0.3, mm.n_seed)
        eta = rng.normal(0, 1.0, mm.n_eta)
        u = rng.normal(0, 3.0, n_u)
        W = rng.normal(0, 10.0, 6)
        d = evaluated(mm, q, eta)
        _, eta_dot = forward_dynamics(mm, d, u, W)
        Fmm = mount_wrench(mm, d, eta_dot, W)
        gr = wheel_ground_reactions(mm, d, eta_dot, u, W)
        assert np.abs(gr.residual).max() < 1e-8 * max(1.0, np.abs(gr.normal).max())
        # independent Newton–Euler of the platform bodies from Pinocchio kinematics
        S, sd, qp = d.S, d.sdot_eta, d.q_pin
        pin.forwardKinematics(model, data, qp, S @ eta, S @ eta_dot + sd)
        pin.updateFramePlacements(model, data)
        p = data.oMf[mm.mount_frame].translation
        bodies = [(mm.base_joint, model.inertias[mm.base_joint] - mm.link0_inertia)]
        bodies += [(model.frames[wi.center_frame].parentJoint,
                    model.inertias[model.frames[wi.center_frame].parentJoint]) for wi in mm.wheels]
        lhs = np.zeros(6)
        for j, I in bodies:
            f = I * data.a[j] + data.v[j].cross(I * data.v[j])  # local frame of joint j
            fw = data.oMi[j].act(f)
            lhs += np.r_[fw.linear, fw.angular - np.cross(p, fw.linear)]
            c = data.oMi[j].act(I.lever)
            lhs -= _at(c, np.array([0, 0, -G * I.mass]), np.zeros(3), p)  # gravity moves to the left side
        rhs = Fmm.copy()
        for k in range(len(mm.wheels)):
            axle = np.cross(np.array([0, 0, 1.0]), gr.headings[k])
            f = gr.longitudinal[k] * gr.headings[k] + gr.lateral[k] * axle + np.array([0, 0, gr.normal[k]])
            rhs += _at(gr.contact_points[k], f, np.zeros(3), p)
        scale = max(1.0, np.abs(lhs).max(), np.abs(Fmm).max())
        assert np.abs(lhs - rhs).max() < 1e-8 * scale, (lhs, rhs)


def test_static_three_wheel_normals_match_statics(tricycle_arm):
    """Arm stretched out out holding a 5 kg load, robot at rest: N_j are the barycentric
    weights of the resultant's line of action in the contact triangle, Σ N = total weight."""
    mm = tricycle_arm
    model = mm.model
    data = model.createData()
    q = mm.neutral_seed()
    q[mm.seed_arm0:] = [1.5708, 1.0, 0.5, 0.0, 1.5708, 0.0]  # reach out, off the centerline
    eta, eta_dot = np.zeros(mm.n_eta), np.zeros(mm.n_eta)
    load = np.array([0, 0, -5.0 * G, 0, 0, 0])
    d = evaluated(mm, q, eta)
    qp = d.q_pin
    tau_hold = pin.computeGeneralizedGravity(model, data, qp)
    J = pin.computeFrameJacobian(model, data, qp, mm.ee_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    tau_hold = tau_hold - J.T @ load
    n_u = len(actuator_names(mm))
    u = np.zeros(n_u)
    u[n_u - mm.n_arm:] = tau_hold[mm.arm_v0:]
    qd, ed = forward_dynamics(mm, d, u, load)
    assert np.abs(ed).max() < 1e-9  # really static
    gr = wheel_ground_reactions(mm, d, eta_dot, u, load)
    m = pin.computeTotalMass(model)
    c = pin.centerOfMass(model, data, qp)
    pin.updateFramePlacements(model, data)
    p_load = data.oMf[mm.ee_frame].translation
    weight = m * G + 5.0 * G
    assert abs(gr.normal.sum() - weight) < 1e-9 * weight
    P = (m * G * c[:2] + 5.0 * G * p_load[:2]) / weight
    tri = gr.contact_points[:, :2]
    bary = np.linalg.solve(np.vstack([tri.T, np.ones(3)]), np.r_[P, 1.0])
    np.testing.assert_allclose(gr.normal, weight * bary, rtol=1e-9, atol=1e-9 * weight)
    assert np.abs(gr.longitudinal).max() < 1e-9 and np.abs(gr.lateral).max() < 1e-9
    # the case is not trivially symmetric: the resultant is well off the centerline
    assert abs((P - c[:2])[1]) > 0.02 or abs(P[1] - q[1]) > 0.02
    assert abs(gr.normal[1] - gr.normal[2]) > 10.0
