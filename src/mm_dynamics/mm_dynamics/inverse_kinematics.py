"""Arm inverse kinematics with the platform pose held: place the end effector on a grasp frame.

Used to set up grasps (Tanner 2001 §4: the operational points p_k must coincide with the object's grasp
points at the start).  Damped least squares on SE(3): e = log6(oMee⁻¹ · oMtarget) in the
end-effector frame, Δq_arm = Jᵀ(J Jᵀ + λ²I)⁻¹ e with J the arm columns of the LOCAL Jacobian,
a fixed iteration cap and tolerance (deterministic), joint limits respected by clamping.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .model import MobileManipulator
from .state import RobotData, evaluate


class UnreachableGrasp(ValueError):
    """The end effector cannot reach the requested frame; the message says how far it stays."""


def solve_arm_ik(mm: MobileManipulator, q_seed: np.ndarray, target: pin.SE3, *, tol: float = 1e-10, max_iter: int = 400,
                 damping: float = 1e-6, max_step: float = 0.2) -> np.ndarray:
    """q_seed with the arm joints moved so that the end-effector frame equals ``target`` (world).

    Parameters
    ----------
    q_seed : (n_seed,) start configuration (the platform pose and wheel angles are kept).
    target : world ← end-effector placement to reach.
    tol : convergence on ‖log6‖ (translation [m] and rotation [rad] stacked).
    max_step : largest joint change per iteration [rad].

    Raises
    ------
    UnreachableGrasp
        When the iteration stalls away from the target (out of reach or beyond joint limits);
        the message gives the remaining position [m] and orientation [rad] error.
    """
    if mm.n_arm == 0:
        raise UnreachableGrasp(f"robot {mm.spec.name!r} has no arm")
    model = mm.model
    state = RobotData(mm)
    data = state.pin
    q = np.array(q_seed, float)
    eta = np.zeros(mm.n_eta)
    arm_idx_q = [model.joints[model.getJointId(n)].idx_q for n in mm.arm_joint_names]
    lower = np.array([model.lowerPositionLimit[i] for i in arm_idx_q])
    upper = np.array([model.upperPositionLimit[i] for i in arm_idx_q])
    a0, n = mm.seed_arm0, mm.n_arm
    err = np.full(6, np.inf)
    for _ in range(max_iter):
        qp = evaluate(mm, state, q, eta, frames=False).q_pin
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacement(model, data, mm.ee_frame)
        err = pin.log6(data.oMf[mm.ee_frame].actInv(target)).vector
        if np.linalg.norm(err) < tol:
            return q
        J = pin.computeFrameJacobian(model, data, qp, mm.ee_frame, pin.ReferenceFrame.LOCAL)[:, mm.arm_v0:]
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), err)
        big = np.abs(dq).max()
        if big > max_step:  # a bounded step keeps far seeds from jumping between solution branches
            dq *= max_step / big
        q[a0:a0 + n] = np.clip(q[a0:a0 + n] + dq, lower, upper)
    raise UnreachableGrasp(f"end effector {model.frames[mm.ee_frame].name!r} stays "
                           f"{np.linalg.norm(err[:3]):.3g} m and {np.linalg.norm(err[3:]):.3g} rad from the grasp frame")
