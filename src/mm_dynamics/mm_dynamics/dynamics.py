"""Reduced (Kane) dynamics, operational-space dynamics, mount wrench and ground reactions.

Kane's equations with generalized speeds η are Sᵀ(M v̇ + h − τ) = 0 with v = S(q) η
(Tanner 2001 eqs. 18–20).  With v̇ = S η̇ + Ṡ η this is eq. (20)

    Q(q) η̇ + f(q, η) + g(q) = B(τ − F_e),   Q = SᵀMS,  f = Sᵀ(M Ṡη + C),  g = SᵀG,  B = Sᵀ,

where M, C = C(q, v) v and G come from Pinocchio (CRBA, RNEA).  The end-effector load
(F_ee, T_ee) of eq. (17) enters as +J_eeᵀ [F_ee; T_ee] (i.e. F_e = −J_eeᵀ W_ee).

Actuators: ``u`` = [driven-wheel torques (about the spin axis, on the wheel, reacting
on fork/body) | steering-group torques (power τ_φ φ̇, about the vertical steering axis,
reacting on the body) | arm joint torques].  Units N m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from .geometry import cross_rows
from .nonholonomic import braked_platform, braked_state, constrained_state, rolling_constraint_matrix

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def actuator_names(mm) -> list[str]:
    """Names of the entries of the actuator vector ``u`` (README, "Actuators")."""
    names = [f"{wi.spec.name}_drive" for wi in mm.wheels if wi.spec.actuation == "driven"]
    names += [f"{g}_steer" for g in mm.groups]
    return names + [f"{n}" for n in mm.arm_joint_names]


@dataclass(frozen=True)
class ActuatorMaps:
    """Constant linear maps of the actuator vector u (built once per model).

    joint : (nv, n_u)      τ = joint @ u, Pinocchio joint efforts of wheel drives and arm joints.
    group : (n_eta, n_u)   steering-group torques acting directly on φ̇ entries of η.
    rate : (n_u, n_seed)   the coordinate rate each effort multiplies: power = u · (rate @ q̇_seed).
    """

    joint: np.ndarray
    group: np.ndarray
    rate: np.ndarray


def actuator_maps(mm) -> ActuatorMaps:
    """The :class:`ActuatorMaps` of ``mm`` (cached on the model)."""
    cache = getattr(mm, "_actuator_maps", None)
    if cache is not None:
        return cache
    names = actuator_names(mm)
    n_u = len(names)
    joint = np.zeros((mm.nv, n_u))
    group = np.zeros((mm.n_eta, n_u))
    rate = np.zeros((n_u, mm.n_seed))
    k = 0
    for wi in mm.wheels:
        if wi.spec.actuation == "driven":
            joint[wi.spin_v, k] = 1.0
            rate[k, wi.spin_seed] = 1.0
            k += 1
    for g in range(mm.n_groups):
        group[mm.eta_group0 + g, k] = 1.0
        rate[k, 3 + g] = 1.0
        k += 1
    for i in range(mm.n_arm):
        joint[mm.arm_v0 + i, k] = 1.0
        rate[k, mm.seed_arm0 + i] = 1.0
        k += 1
    cache = ActuatorMaps(joint, group, rate)
    mm._actuator_maps = cache
    return cache


def joint_torques(mm, u: np.ndarray) -> np.ndarray:
    """Pinocchio joint efforts τ (nv,) of the wheel-drive and arm actuators in ``u``."""
    return actuator_maps(mm).joint @ u


def actuator_power(mm, u: np.ndarray, qdot_seed: np.ndarray) -> float:
    """Power the actuators put in [W]: Σ τ_drive ṡ + Σ τ_φ φ̇ + Σ τ_arm q̇."""
    return float(u @ (actuator_maps(mm).rate @ qdot_seed))


def reduced_input(mm, S: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Generalized active force of the actuators in η-space: Sᵀτ + E τ_φ (B(τ), eq. 20)."""
    maps = actuator_maps(mm)
    return S.T @ (maps.joint @ u) + maps.group @ u


def reduced_input_matrix(mm, S: np.ndarray) -> np.ndarray:
    """B (n_eta, n_u) with B u = :func:`reduced_input` (mm, S, u)."""
    maps = actuator_maps(mm)
    return S.T @ maps.joint + maps.group


def ee_jacobian(mm, q_pin: np.ndarray) -> np.ndarray:
    """Pinocchio Jacobian (6, nv) of the end-effector frame, world-aligned axes at the ee point."""
    return pin.computeFrameJacobian(mm.model, mm.data, q_pin, mm.ee_frame, LWA)


@dataclass
class ReducedDynamics:
    """Terms of eq. (20) at one state, plus the kinematic maps they were built from."""

    Q: np.ndarray          # (n_eta, n_eta) reduced mass matrix
    f: np.ndarray          # (n_eta,) Sᵀ(M Ṡη + C v)
    g: np.ndarray          # (n_eta,) Sᵀ G
    S: np.ndarray          # (nv, n_eta)
    sdot_eta: np.ndarray   # (nv,)
    qdot_seed: np.ndarray  # (n_seed,)
    q_pin: np.ndarray
    v: np.ndarray


def reduced_dynamics(mm, q_seed: np.ndarray, eta: np.ndarray) -> ReducedDynamics:
    """Reduced dynamics Q η̇ + f + g = B(τ − F_e), Tanner 2001 eq. (20)."""
    S, sd, qd, qp, v = constrained_state(mm, q_seed, eta)
    model, data = mm.model, mm.data
    M = pin.crba(model, data, qp)
    G = pin.computeGeneralizedGravity(model, data, qp)
    b = pin.rnea(model, data, qp, v, sd)  # M Ṡη + C v + G
    Q = S.T @ M @ S
    g = S.T @ G
    f = S.T @ b - g
    return ReducedDynamics(Q, f, g, S, sd, qd, qp, v)


def forward_dynamics(mm, q_seed: np.ndarray, eta: np.ndarray, u: np.ndarray,
                     ee_wrench: np.ndarray | None = None, free: slice | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(q̇_seed, η̇) from eq. (20) solved for η̇: Q η̇ = B(τ − F_e) − f − g.

    The hot path of every simulation step: one CRBA, one RNEA (M Ṡη + C v + G in one
    call) and a Cholesky solve of the (n_eta × n_eta) system.

    Parameters
    ----------
    u : (n_u,) actuator efforts [N m], see :func:`actuator_names`.
    ee_wrench : (6,) optional end-effector load [F_ee; T_ee] in ``world`` axes at the
        end-effector point [N, N m] (eq. 17).
    free : optional slice of η that moves; the other reduced speeds are locked at zero (a braked
        platform: η_base ≡ 0, the brakes and the ground take whatever holds them) and get η̇ = 0.
        Only the free rows of eq. (20) are solved: Q_ff η̇_f = rhs_f.
    """
    model, data = mm.model, mm.data
    maps = mm._actuator_maps
    if braked_platform(mm, eta, free):  # arm only: no S needed (exact, see nonholonomic.braked_platform)
        qd, qp, v = braked_state(mm, q_seed, eta)
        a0 = mm.arm_v0
        M = pin.crba(model, data, qp)
        tau = (maps.joint @ u - pin.rnea(model, data, qp, v, np.zeros(mm.nv)))[a0:]
        if ee_wrench is not None:
            tau += ee_jacobian(mm, qp)[:, a0:].T @ ee_wrench
        _, ed_arm, info = dposv(M[a0:, a0:], tau)
        if info != 0:
            raise FloatingPointError(f"arm mass matrix not positive definite (LAPACK info {info})")
        eta_dot = np.zeros(mm.n_eta)
        eta_dot[mm.eta_arm0:] = ed_arm
        return qd, eta_dot
    S, sd, qd, qp, v = constrained_state(mm, q_seed, eta)
    M = pin.crba(model, data, qp)
    tau = maps.joint @ u - pin.rnea(model, data, qp, v, sd)
    if ee_wrench is not None:
        tau += ee_jacobian(mm, qp).T @ ee_wrench
    if free is None:
        rhs = S.T @ tau
        if mm.n_groups:
            rhs += maps.group @ u
        _, eta_dot, info = dposv(S.T @ (M @ S), rhs)
    else:
        Sf = S[:, free]
        rhs = Sf.T @ tau
        if mm.n_groups:
            rhs += maps.group[free] @ u
        _, ed_free, info = dposv(Sf.T @ (M @ Sf), rhs)
        eta_dot = np.zeros(mm.n_eta)
        eta_dot[free] = ed_free
    if info != 0:
        raise FloatingPointError(f"reduced mass matrix Q not positive definite (LAPACK info {info})")
    return qd, eta_dot


@dataclass
class OperationalSpace:
    """Operational-space dynamics at the end effector, Tanner 2001 eq. (21).

    Λ p̈ + μ + ν = F + W_ee with p̈ = [a_ee; α_ee] (classical acceleration of the ee point
    and angular acceleration, world axes), J p-velocity Jacobian in η (6, n_eta).
    """

    J: np.ndarray
    Jdot_eta: np.ndarray
    Lambda: np.ndarray
    Jbar: np.ndarray
    mu: np.ndarray
    nu: np.ndarray
    reduced: ReducedDynamics | None   # None on the braked-platform fast path
    free: slice | None = None

    def actuator_force(self, mm, u: np.ndarray) -> np.ndarray:
        """F = J̄ᵀ B τ: the operational force the actuators produce (eq. 21)."""
        if self.reduced is None:  # braked platform: B τ on the arm rows is the arm joint torques
            return self.Jbar.T @ (mm._actuator_maps.joint @ u)[mm.arm_v0:]
        Bu = reduced_input(mm, self.reduced.S, u)
        return self.Jbar.T @ (Bu if self.free is None else Bu[self.free])


def operational_space(mm, q_seed: np.ndarray, eta: np.ndarray, free: slice | None = None) -> OperationalSpace:
    """Λ = (J Q⁻¹ Jᵀ)⁻¹, J̄ = Q⁻¹JᵀΛ, μ = J̄ᵀf − Λ J̇η, ν = J̄ᵀg (Tanner 2001 eq. 21).

    free : optional slice of moving reduced speeds (see :func:`forward_dynamics`); J, J̄ then have
        only those columns/rows and Λ is the end-effector inertia with the others locked.
    """
    model, data = mm.model, mm.data
    if braked_platform(mm, eta, free):  # arm only: S's arm block is the identity, Ṡη = 0 (exact)
        _, qp, v = braked_state(mm, q_seed, eta)
        a0 = mm.arm_v0
        M = pin.crba(model, data, qp)
        G = pin.computeGeneralizedGravity(model, data, qp)
        b = pin.rnea(model, data, qp, v, np.zeros(mm.nv))
        J = ee_jacobian(mm, qp)[:, a0:]
        Q, f, g = M[a0:, a0:], (b - G)[a0:], G[a0:]
        rd = None
        pin.forwardKinematics(model, data, qp, v, np.zeros(mm.nv))
    else:
        rd = reduced_dynamics(mm, q_seed, eta)
        J = ee_jacobian(mm, rd.q_pin) @ rd.S
        pin.forwardKinematics(model, data, rd.q_pin, rd.v, rd.sdot_eta)
        Q, f, g = rd.Q, rd.f, rd.g
        if free is not None:
            J, Q, f, g = J[:, free], Q[free, free], f[free], g[free]
    pin.updateFramePlacement(model, data, mm.ee_frame)
    acc = pin.getFrameClassicalAcceleration(model, data, mm.ee_frame, LWA)
    jdot_eta = np.concatenate([acc.linear, acc.angular])  # J̇η = J̇_pin v + J_pin Ṡη
    Qinv_Jt = np.linalg.solve(Q, J.T)
    Lam = np.linalg.inv(J @ Qinv_Jt)
    Lam = 0.5 * (Lam + Lam.T)
    Jbar = Qinv_Jt @ Lam
    mu = Jbar.T @ f - Lam @ jdot_eta
    nu = Jbar.T @ g
    return OperationalSpace(J, jdot_eta, Lam, Jbar, mu, nu, rd, free)


def _world_force_at(oMi: pin.SE3, f_local: pin.Force, point: np.ndarray) -> np.ndarray:
    """A spatial force given in joint frame i → [force; moment about ``point``], world axes."""
    fw = oMi.act(f_local)  # world axes, moment about the world origin
    return np.concatenate([fw.linear, fw.angular - np.cross(point, fw.linear)])


def mount_wrench(mm, q_seed: np.ndarray, eta: np.ndarray, eta_dot: np.ndarray,
                 ee_wrench: np.ndarray | None = None) -> np.ndarray:
    """[F^mm; T^mm]: the wrench the manipulator exerts on the platform (Tanner 2001 eqs. 6–10).

    World axes, moment about point mm [N, N m].  Includes the arm's link 0 (rigidly
    mounted), all moving links, and the end-effector load; computed by RNEA at the
    actual acceleration v̇ = S η̇ + Ṡ η.
    """
    model, data = mm.model, mm.data
    S, sd, _, qp, v = constrained_state(mm, q_seed, eta)
    a = S @ eta_dot + sd
    fext = None
    if ee_wrench is not None and mm.n_arm:
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacement(model, data, mm.ee_frame)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        jee = model.frames[mm.ee_frame].parentJoint
        p_ee = data.oMf[mm.ee_frame].translation
        # world wrench at the ee point → spatial force at world origin → joint frame
        f_o = pin.Force(ee_wrench[:3], ee_wrench[3:] + np.cross(p_ee, ee_wrench[:3]))
        fext[jee] = data.oMi[jee].actInv(f_o)
    if fext is None:
        pin.rnea(model, data, qp, v, a)
    else:
        pin.rnea(model, data, qp, v, a, fext)
    pin.updateFramePlacement(model, data, mm.mount_frame)
    p_mm = data.oMf[mm.mount_frame].translation
    on_arm = np.zeros(6)
    if mm.n_arm:
        j1 = mm.arm_first_joint
        on_arm += _world_force_at(data.oMi[j1], data.f[j1], p_mm)
    I0 = mm.link0_inertia
    vb, ab = data.v[mm.base_joint], data.a_gf[mm.base_joint]
    f0 = I0 * ab + vb.cross(I0 * vb)
    on_arm += _world_force_at(data.oMi[mm.base_joint], f0, p_mm)
    return -on_arm


@dataclass
class GroundReactions:
    """Ground reaction on every wheel at its contact point [N].

    ``longitudinal`` along the wheel heading x_w, ``lateral`` along its axle y_w,
    ``normal`` along world z.  ``residual`` (6,) is the part of the whole-robot
    momentum balance the reactions leave unexplained (≈ 0; a check).
    """

    longitudinal: np.ndarray
    lateral: np.ndarray
    normal: np.ndarray
    contact_points: np.ndarray  # (w, 3) world
    headings: np.ndarray        # (w, 3) world x_w
    residual: np.ndarray
    multiplier_map: np.ndarray | None = None  # (2w, r) ∂[longitudinal, lateral per wheel]/∂(generalized force
    multiplier_rows: list | None = None       # on the velocity rows ``multiplier_rows``): the tangential solve
    com: np.ndarray | None = None          # (3,) whole-robot mass center [m]
    momentum_rate: np.ndarray | None = None  # (6,) ḣ: linear [N] and angular about the mass center [N m]
    ee_point: np.ndarray | None = None     # (3,) end-effector point [m]


def wheel_ground_reactions(mm, q_seed: np.ndarray, eta: np.ndarray, eta_dot: np.ndarray,
                           u: np.ndarray, ee_wrench: np.ndarray | None = None, braked: bool = False
                           ) -> GroundReactions:
    """Every wheel's ground reaction (longitudinal, lateral, normal) at one state.

    Tangential parts are the multipliers of the rolling constraints: M v̇ + h − τ − J_eeᵀW
    = Aᵀλ over the rows the contact forces reach (base twist, spins, castor swivels;
    steering rows also carry the linkage and are left out; ``braked``: the wheels are locked, their
    spin rows carry the brake torques and are left out too).  Normal forces close the
    whole robot's vertical force and horizontal moment balance, dḣ_G = m g + Σ F_j + W_ee
    (Pinocchio centroidal dynamics).  With more than three wheels, or redundant lateral
    constraints, the split is statically indeterminate and the least-norm one is returned.
    """
    model, data = mm.model, mm.data
    S, sd, _, qp, v = constrained_state(mm, q_seed, eta)
    a = S @ eta_dot + sd
    A = rolling_constraint_matrix(mm, qp)
    resid = pin.rnea(model, data, qp, v, a) - joint_torques(mm, u)
    W = np.zeros(6) if ee_wrench is None else np.asarray(ee_wrench, float)
    if ee_wrench is not None and mm.n_arm:
        resid -= ee_jacobian(mm, qp).T @ W
    spins = [] if braked else [wi.spin_v for wi in mm.wheels]
    rows = [0, 1, 2] + spins + [wi.swivel_v for wi in mm.wheels if wi.swivel_v >= 0]
    P = np.linalg.pinv(A[:, rows].T)
    lam = P @ resid[rows]
    nw = len(mm.wheels)
    pin.forwardKinematics(model, data, qp)
    for wi in mm.wheels:
        pin.updateFramePlacement(model, data, wi.center_frame)
    if mm.n_arm:
        pin.updateFramePlacement(model, data, mm.ee_frame)
    ez = np.array([0.0, 0.0, 1.0])
    pts = np.zeros((nw, 3))
    heads = np.zeros((nw, 3))
    tang = np.zeros((nw, 3))
    for j, wi in enumerate(mm.wheels):
        oMf = data.oMf[wi.center_frame]
        axle = oMf.rotation[:, 1]
        heads[j] = (axle[1], -axle[0], 0.0)  # axle × e_z
        pts[j] = oMf.translation - wi.spec.radius * ez
        tang[j] = lam[2 * j] * heads[j] + lam[2 * j + 1] * axle
    pin.computeCentroidalMomentumTimeVariation(model, data, qp, v, a)
    c = data.com[0]
    dhg = np.concatenate([data.dhg.linear, data.dhg.angular])
    mass = data.mass[0]
    p_ee = np.zeros(3)
    if mm.n_arm:
        p_ee = data.oMf[mm.ee_frame].translation
    known = np.zeros(6)
    known[:3] = mass * model.gravity.linear + tang.sum(axis=0) + W[:3]
    known[3:] = cross_rows(pts - c, tang).sum(axis=0) + cross_rows((p_ee - c)[None], W[None, :3])[0] + W[3:]
    need = dhg - known
    rel = pts - c
    Amat = np.vstack([np.ones(nw), rel[:, 1], -rel[:, 0]])  # Fz, Mx, My of normal forces
    normal = np.linalg.lstsq(Amat, need[[2, 3, 4]], rcond=None)[0]
    total = known.copy()
    total[2] += normal.sum()
    total[3] += rel[:, 1] @ normal
    total[4] += -rel[:, 0] @ normal
    return GroundReactions(lam[0::2].copy(), lam[1::2].copy(), normal, pts, heads, dhg - total, P, rows, c.copy(),
                           dhg, p_ee.copy())


def kinetic_energy(mm, q_seed: np.ndarray, eta: np.ndarray) -> float:
    """Kinetic energy ½ vᵀ M v [J] with v = S η."""
    _, _, _, qp, v = constrained_state(mm, q_seed, eta)
    return float(pin.computeKineticEnergy(mm.model, mm.data, qp, v))


def potential_energy(mm, q_seed: np.ndarray) -> float:
    """Gravitational potential energy Σ m_i g z_ci [J] (zero at z = 0 of ``world``)."""
    return float(pin.computePotentialEnergy(mm.model, mm.data, mm.pin_configuration(q_seed)))


@dataclass(frozen=True)
class FrameMotion:
    """Pose, twist and classical acceleration of a frame (world axes, at the frame's origin)."""

    p: np.ndarray    # (3,) position [m]
    R: np.ndarray    # (3,3) world ← ee
    v: np.ndarray    # (3,) [m/s]
    w: np.ndarray    # (3,) [rad/s]
    a: np.ndarray    # (3,) [m/s²]
    al: np.ndarray   # (3,) [rad/s²]


def ee_motion(mm, q_seed: np.ndarray, eta: np.ndarray, eta_dot: np.ndarray | None = None) -> FrameMotion:
    """End-effector motion from (q, η, η̇): v_ee = J η, a_ee = J η̇ + J̇ η (zero η̇ if not given)."""
    if braked_platform(mm, eta, slice(mm.eta_arm0, None)) and (eta_dot is None or not np.any(eta_dot[:mm.eta_arm0])):
        _, qp, v = braked_state(mm, q_seed, eta)  # platform at rest: v = [0; η_arm], a = [0; η̇_arm]
        a = np.zeros(mm.nv)
        if eta_dot is not None:
            a[mm.arm_v0:] = eta_dot[mm.eta_arm0:]
    else:
        S, sd, _, qp, v = constrained_state(mm, q_seed, eta)
        a = sd if eta_dot is None else S @ eta_dot + sd   # d/dt (S η) = S η̇ + Ṡ η
    model, data = mm.model, mm.data
    pin.forwardKinematics(model, data, qp, v, a)
    M = pin.updateFramePlacement(model, data, mm.ee_frame)
    vel = pin.getFrameVelocity(model, data, mm.ee_frame, LWA)
    acc = pin.getFrameClassicalAcceleration(model, data, mm.ee_frame, LWA)
    return FrameMotion(M.translation.copy(), M.rotation.copy(), vel.linear.copy(), vel.angular.copy(),
                             acc.linear.copy(), acc.angular.copy())
