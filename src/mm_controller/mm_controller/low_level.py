"""Per-robot actuator laws (no ROS).  The centralized team controller arrives with a later issue.

``DriveSteerPD`` is the law of Tanner 2001 Example 1: constant traction torque and a PD
steering law τ_s = −k_p (φ − φ_ref(t)) − k_d φ̇, optionally with the arm held by a joint
PD plus gravity compensation τ = G_arm(q) + K_p (q_ref − q) − K_d q̇.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pinocchio as pin

from mm_dynamics.dynamics import actuator_names, operational_space, reduced_input_matrix
from mm_dynamics.model import MobileManipulator
from mm_dynamics.state import RobotData

ReferenceFn = Callable[[float], tuple[float, float]]


class DriveSteerPD:
    """Actuator vector u(t, data) (data: a ``mm_dynamics.state.RobotData`` evaluated at (q, η)) in the order of :func:`mm_dynamics.dynamics.actuator_names`.

    Parameters
    ----------
    mm : MobileManipulator
    drive_torque : {wheel name: τ_d [N m]} for driven wheels (others get 0).
    steer : {group: (k_p [N m/rad], k_d [N m s/rad], reference r(t) -> (φ_ref, φ̇_ref))}.
    arm_hold : optional (k_p, k_d, q_ref (n_arm,)) joint gains [N m/rad, N m s/rad].
    """

    def __init__(self, mm: MobileManipulator, drive_torque: dict[str, float],
                 steer: dict[str, tuple[float, float, ReferenceFn]],
                 arm_hold: tuple[float, float, np.ndarray] | None = None) -> None:
        self.mm = mm
        names = actuator_names(mm)
        self.n_u = len(names)
        self.u_const = np.zeros(self.n_u)
        for wheel, tau in drive_torque.items():
            self.u_const[names.index(f"{wheel}_drive")] = tau
        self.steer = [(names.index(f"{g}_steer"), 3 + mm.groups.index(g), mm.eta_group0 + mm.groups.index(g),
                       kp, kd, ref) for g, (kp, kd, ref) in steer.items()]
        self.arm_hold = arm_hold
        self.arm_u0 = self.n_u - mm.n_arm
        self._pin = mm.model.createData()   # scratch for the gravity term

    def __call__(self, t: float, data: RobotData) -> np.ndarray:
        q, eta = data.q, data.eta
        u = self.u_const.copy()
        for iu, iq, ie, kp, kd, ref in self.steer:
            r, _ = ref(t)
            u[iu] = -kp * (q[iq] - r) - kd * eta[ie]
        if self.arm_hold is not None:
            mm = self.mm
            kp, kd, q_ref = self.arm_hold
            G = pin.computeGeneralizedGravity(mm.model, self._pin, data.q_pin)
            qa = q[mm.seed_arm0:]
            u[self.arm_u0:] = G[mm.arm_v0:] + kp * (q_ref - qa) - kd * eta[mm.eta_arm0:]
        return u


class ArmHold:
    """Holding controller: braked platform, arm joint PD with gravity and load compensation.

        τ_arm = G_arm(q) − J_armᵀ W_load + K_p (q_ref(t) − q_arm) − K_d q̇_arm,

    with G the generalized gravity of the whole robot (arm rows), J_arm the arm columns of the
    end-effector Jacobian (world axes at the ee point) and W_load the expected wrench of the object on
    the end effector (the static share from the initial equilibrium): at q = q_ref, at rest, under that
    load the arm is in equilibrium with zero PD error.  Wheels and steering get no torque (the brakes
    lock the platform: integrate with ``free = mm.arm_eta`` slice).

    Parameters
    ----------
    kp, kd : joint gains [N m/rad], [N m s/rad] (scalars or per joint).
    q_ref : t -> (n_arm,) joint reference [rad].
    load : (6,) W_load [N, N m].
    """

    def __init__(self, mm: MobileManipulator, kp, kd, q_ref: Callable[[float], np.ndarray], load: np.ndarray) -> None:
        self.mm = mm
        self.kp = np.broadcast_to(np.asarray(kp, float), (mm.n_arm,)).copy()
        self.kd = np.broadcast_to(np.asarray(kd, float), (mm.n_arm,)).copy()
        self.q_ref = q_ref
        self.load = np.asarray(load, float)
        self.n_u = len(actuator_names(mm))
        self.arm_u0 = self.n_u - mm.n_arm
        self._pin = mm.model.createData()   # scratch for G and J

    def __call__(self, t: float, data: RobotData) -> np.ndarray:
        mm, q, eta = self.mm, data.q, data.eta
        G = pin.computeGeneralizedGravity(mm.model, self._pin, data.q_pin)[mm.arm_v0:]
        J = pin.computeFrameJacobian(mm.model, self._pin, data.q_pin, mm.ee_frame,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:, mm.arm_v0:]
        u = np.zeros(self.n_u)
        u[self.arm_u0:] = (G - J.T @ self.load + self.kp * (self.q_ref(t) - q[mm.seed_arm0:])
                           - self.kd * eta[mm.eta_arm0:])
        return u


class BrakeToStop:
    """Safe stop after the team controller is lost (robot-local: needs no message from anyone).

    From the fault time t_f every mobility speed ξ_i follows s(t) ξ_i(t_f) with the common time scale
    s(t) = max(0, 1 − (t − t_f)/T) — every robot holding the object uses the same T (the task's maximum
    speed over the braking deceleration), so the team decelerates as one formation, each base along its own
    path and all at rest at t_f + T; a robot's deceleration is ξ(t_f)/T.  Steering angles and arm joints hold
    their values at t_f.  Computed torque in the reduced coordinates (eq. 20) with the measured grasp load:

        η̇_des = [ṡ ξ_f + k_v (s ξ_f − ξ);  k_p (φ_f − φ) − k_d φ̇;  k_p (q_f − q_arm) − k_d q̇_arm],
        Γ = Q η̇_des + f + g − Jᵀ W,     u = B⁺ Γ  (B: eq. 20's input map, least squares).

    Parameters: mm; t_f [s] and the state (q_f, η_f) at the fault; T [s]; gains [1/s, 1/s², 1/s].
    """

    def __init__(self, mm: MobileManipulator, t_f: float, q_f: np.ndarray, eta_f: np.ndarray, stop_time: float,
                 k_v: float = 5.0, kp: float = 100.0, kd: float = 20.0) -> None:
        self.mm, self.t_f, self.T = mm, float(t_f), float(stop_time)
        self.xi_f = np.array(eta_f[:mm.n_mobility], float)
        self.q_f = np.array(q_f, float)
        self.k_v, self.kp, self.kd = k_v, kp, kd

    def scale(self, t: float) -> tuple[float, float]:
        """(s, ṡ) of the common braking profile at t."""
        x = (t - self.t_f) / self.T
        return (max(0.0, 1.0 - x), -1.0 / self.T if x < 1.0 else 0.0)

    def __call__(self, t: float, data: RobotData, load: np.ndarray) -> np.ndarray:
        """u at time t [s] from data (evaluated at the robot's state, full level) and the grasp load [N, N m]."""
        mm, q, eta = self.mm, data.q, data.eta
        osp = operational_space(mm, data)
        rd = osp.reduced
        s, sd = self.scale(t)
        ed = np.empty(mm.n_eta)
        nm = mm.n_mobility
        ed[:nm] = sd * self.xi_f + self.k_v * (s * self.xi_f - eta[:nm])
        for j in range(mm.n_groups):
            ie, iq = nm + j, 3 + j
            ed[ie] = self.kp * (self.q_f[iq] - q[iq]) - self.kd * eta[ie]
        ed[mm.eta_arm0:] = self.kp * (self.q_f[mm.seed_arm0:] - q[mm.seed_arm0:]) - self.kd * eta[mm.eta_arm0:]
        gamma = rd.Q @ ed + rd.f + rd.g - osp.J.T @ np.asarray(load, float)
        return np.linalg.lstsq(reduced_input_matrix(mm, rd.S), gamma, rcond=None)[0]
