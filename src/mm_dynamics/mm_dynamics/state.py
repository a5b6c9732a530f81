"""Per-robot data evaluated at one state (q, η), Pinocchio-style: the model (``MobileManipulator``) is constant,
a :class:`RobotData` holds what one state costs, and :func:`evaluate` computes it once for every consumer
(``dynamics.forward_dynamics``, ``operational_space``, ``ee_motion``, ``wheel_ground_reactions``, the
stability margins and the carry controller all read it).

Everything is in the coordinates of the README's "Coordinates": q_seed, η, Pinocchio's (q_pin, v); world axes
for frames and Jacobians (Pinocchio's LOCAL_WORLD_ALIGNED, at the frame's origin).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .kernels import constrained_state_kernel
from .model import MobileManipulator

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotData:
    """What :func:`evaluate` computed at one state of one robot (reused: evaluate overwrites it in place).

    Always (``evaluate``, any level):
      q, eta : the state (copies); S (nv, n_eta): v = S η; sdot_eta (nv,) Ṡη; qdot_seed (n_seed,); q_pin; v;
      M (nv, nv) joint-space mass matrix (CRBA); bias (nv,) = M Ṡη + C v + G (RNEA at v̇ = Ṡη) [N, N m].
    Full level (``frames=True``, the default):
      gravity (nv,) G; J_pin (6, nv) end-effector Jacobian; J = J_pin S (6, n_eta);
      ee_p (3,) [m], ee_R (3, 3) world ← ee, ee_v, ee_w (3,) [m/s, rad/s], ee_a, ee_al (3,) the classical
      accelerations at η̇ = 0, i.e. J̇η [m/s², rad/s²];
      Q = SᵀMS, f = Sᵀ(M Ṡη + C v), g = SᵀG (Tanner 2001 eq. 20).
    On first request (``dynamics._ground_geometry``; once per evaluation): the wheel contacts, the rolling
      constraint matrix and the pseudo-inverses of the ground-reaction solve, the centroidal map.
    """

    def __init__(self, mm: MobileManipulator) -> None:
        nv, ne = mm.nv, mm.n_eta
        self.pin = mm.model.createData()
        self.q = np.zeros(mm.n_seed)
        self.eta = np.zeros(ne)
        self.S = np.zeros((nv, ne))
        self.sdot_eta = np.zeros(nv)
        self.qdot_seed = np.zeros(mm.n_seed)
        self.q_pin = pin.neutral(mm.model)
        self.v = np.zeros(nv)
        self.M = self.bias = self.gravity = self.J_pin = self.J = None
        self.ee_p = self.ee_R = self.ee_v = self.ee_w = self.ee_a = self.ee_al = None
        self.Q = self.f = self.g = None
        self.full = False
        self.ground = None       # dynamics._ground_geometry's cache for this evaluation


def evaluate(mm: MobileManipulator, data: RobotData, q_seed: np.ndarray, eta: np.ndarray,
             frames: bool = True) -> RobotData:
    """Evaluate robot ``mm`` at (q_seed, η) into ``data`` (returned).

    One compiled pass gives S, Ṡη, q̇_seed, q_pin and v (``kernels.constrained_state_kernel``); then one CRBA
    and one RNEA.  ``frames`` (default) adds gravity, the end-effector frame, Jacobian and J̇η and the reduced
    terms Q, f, g — what the operational space, the controller and the margins need; the integrator's
    intermediate stages pass ``frames=False``."""
    lay = mm.state_layout
    np.copyto(data.q, q_seed)
    np.copyto(data.eta, eta)
    constrained_state_kernel(data.q, data.eta, lay.dims, lay.wf, lay.wi, lay.mob, lay.cf, lay.ci, lay.qmap,
                             data.S, data.sdot_eta, data.qdot_seed, data.q_pin, data.v)
    model, pd = mm.model, data.pin
    data.M = pin.crba(model, pd, data.q_pin)
    data.bias = pin.rnea(model, pd, data.q_pin, data.v, data.sdot_eta)
    data.ground = None
    data.full = frames
    if not frames:
        data.J_pin = None
        return data
    if mm.ee_frame >= 0:
        pin.forwardKinematics(model, pd, data.q_pin, data.v, data.sdot_eta)
        oMf = pin.updateFramePlacement(model, pd, mm.ee_frame)
        vel = pin.getFrameVelocity(model, pd, mm.ee_frame, LWA)
        acc = pin.getFrameClassicalAcceleration(model, pd, mm.ee_frame, LWA)
        data.ee_p, data.ee_R = oMf.translation.copy(), oMf.rotation.copy()
        data.ee_v, data.ee_w, data.ee_a, data.ee_al = vel.linear, vel.angular, acc.linear, acc.angular
        data.J_pin = pin.computeFrameJacobian(model, pd, data.q_pin, mm.ee_frame, LWA)
        data.J = data.J_pin @ data.S
    data.gravity = pin.computeGeneralizedGravity(model, pd, data.q_pin)
    St = data.S.T
    data.Q = St @ data.M @ data.S
    data.g = St @ data.gravity
    data.f = St @ data.bias - data.g
    return data


def ee_jacobian(mm: MobileManipulator, data: RobotData) -> np.ndarray:
    """Pinocchio Jacobian (6, nv) of the end-effector frame at data's state, world-aligned axes at the ee point
    (computed on first use after a ``frames=False`` evaluation)."""
    if data.J_pin is None:
        data.J_pin = pin.computeFrameJacobian(mm.model, data.pin, data.q_pin, mm.ee_frame, LWA)
    return data.J_pin


def evaluated(mm: MobileManipulator, q_seed: np.ndarray, eta: np.ndarray) -> RobotData:
    """A new :class:`RobotData` evaluated at (q_seed, η) (full level): for one-off queries and tests; hot loops
    keep their data and call :func:`evaluate`."""
    return evaluate(mm, RobotData(mm), q_seed, eta)
