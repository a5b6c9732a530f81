"""Reduced (Kane) dynamics, operational-space dynamics, mount wrench and ground reactions.

Kane's equations with generalized speeds η are Sᵀ(M v̇ + h − τ) = 0 with v = S(q) η
(Tanner 2001 eqs. 18–20).  With v̇ = S η̇ + Ṡ η this is eq. (20)

    Q(q) η̇ + f(q, η) + g(q) = B(τ − F_e),   Q = SᵀMS,  f = Sᵀ(M Ṡη + C),  g = SᵀG,  B = Sᵀ,

where M, C = C(q, v) v and G come from Pinocchio (CRBA, RNEA).  The end-effector load
(F_ee, T_ee) of eq. (17) enters as +J_eeᵀ [F_ee; T_ee] (i.e. F_e = −J_eeᵀ W_ee).

Every function here reads a ``state.RobotData`` that ``state.evaluate`` filled at one state (q, η): the
state is evaluated once and shared (README "Speed").

Actuators: ``u`` = [driven-wheel torques (about the spin axis, on the wheel, reacting
on fork/body) | steering-group torques (power τ_φ φ̇, about the vertical steering axis,
reacting on the body) | arm joint torques].  Units N m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .kernels import (ground_geometry_kernel, ground_reactions_kernel, operational_space_kernel, pinv_kernel,
                      reduced_forward_dynamics_kernel)
from .model import MobileManipulator
from .nonholonomic import wheel_frames
from .state import RobotData, ee_jacobian

_NO_WRENCH = np.zeros(0)
_NO_JACOBIAN = np.zeros((0, 0))


def actuator_names(mm: MobileManipulator) -> list[str]:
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


def actuator_maps(mm: MobileManipulator) -> ActuatorMaps:
    """Build the :class:`ActuatorMaps` of ``mm`` (its constructor stores them as ``mm.actuators``)."""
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
    return ActuatorMaps(np.ascontiguousarray(joint), np.ascontiguousarray(group), rate)


def actuator_power(mm: MobileManipulator, u: np.ndarray, qdot_seed: np.ndarray) -> float:
    """Power the actuators put in [W]: Σ τ_drive ṡ + Σ τ_φ φ̇ + Σ τ_arm q̇."""
    return float(u @ (mm.actuators.rate @ qdot_seed))


def reduced_input(mm: MobileManipulator, S: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Generalized active force of the actuators in η-space: Sᵀτ + E τ_φ (B(τ), eq. 20)."""
    maps = mm.actuators
    return S.T @ (maps.joint @ u) + maps.group @ u


def reduced_input_matrix(mm: MobileManipulator, S: np.ndarray) -> np.ndarray:
    """B (n_eta, n_u) with B u = :func:`reduced_input` (mm, S, u)."""
    maps = mm.actuators
    return S.T @ maps.joint + maps.group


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


def _require_full(data: RobotData, what: str) -> None:
    if not data.full:
        raise ValueError(f"{what} needs a full evaluation of the state (state.evaluate(..., frames=True))")


def reduced_dynamics(mm: MobileManipulator, data: RobotData) -> ReducedDynamics:
    """Reduced dynamics Q η̇ + f + g = B(τ − F_e), Tanner 2001 eq. (20), at data's state (full evaluation)."""
    _require_full(data, "reduced_dynamics")
    return ReducedDynamics(data.Q, data.f, data.g, data.S, data.sdot_eta, data.qdot_seed, data.q_pin, data.v)


def forward_dynamics(mm: MobileManipulator, data: RobotData, u: np.ndarray, ee_wrench: np.ndarray | None = None,
                     free: slice | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(q̇_seed, η̇) at data's state from eq. (20) solved for η̇: Q η̇ = B(τ − F_e) − f − g (new arrays).

    The hot path of every simulation step: data holds S, Ṡη, M and M Ṡη + C v + G of the state (one
    ``evaluate``, any level); the rest is one compiled call (``kernels.reduced_forward_dynamics_kernel``:
    Q = SᵀMS, the right-hand side and a Cholesky solve).

    Parameters
    ----------
    u : (n_u,) actuator efforts [N m], see :func:`actuator_names`.
    ee_wrench : (6,) optional end-effector load [F_ee; T_ee] in ``world`` axes at the
        end-effector point [N, N m] (eq. 17).
    free : optional slice of η that moves; the other reduced speeds are locked at zero (a braked
        platform: η_base ≡ 0, the brakes and the ground take whatever holds them) and get η̇ = 0.
        Only the free rows of eq. (20) are solved: Q_ff η̇_f = rhs_f.  With the platform speeds zero this
        is exactly the arm's own equation M_aa q̈ = τ − h_a: the arm columns of S are [0; I] and Ṡη = 0.
    """
    maps = mm.actuators
    f0, f1 = (0, mm.n_eta) if free is None else free.indices(mm.n_eta)[:2]
    if ee_wrench is None:
        J, W = _NO_JACOBIAN, _NO_WRENCH
    else:
        J, W = ee_jacobian(mm, data), np.ascontiguousarray(ee_wrench, dtype=float)
    eta_dot = np.empty(mm.n_eta)
    info = reduced_forward_dynamics_kernel(data.S, data.M, data.bias, maps.joint, maps.group,
                                           np.ascontiguousarray(u, dtype=float), J, W, f0, f1, eta_dot)
    if info != 0:
        raise FloatingPointError(f"reduced mass matrix Q not positive definite (pivot {info})")
    return data.qdot_seed.copy(), eta_dot


@dataclass
class OperationalSpace:
    """Operational-space dynamics at the end effector, Tanner 2001 eq. (21).

    Λ p̈ + μ + ν = F + W_ee with p̈ = [a_ee; α_ee] (classical acceleration of the ee point
    and angular acceleration, world axes), J p-velocity Jacobian in η (6, n_eta); with ``free``,
    J has only the free columns and J̄ only the free rows.
    """

    J: np.ndarray
    Jdot_eta: np.ndarray
    Lambda: np.ndarray
    Jbar: np.ndarray
    mu: np.ndarray
    nu: np.ndarray
    reduced: ReducedDynamics
    free: slice | None = None

    def actuator_force(self, mm: MobileManipulator, u: np.ndarray) -> np.ndarray:
        """F = J̄ᵀ B τ: the operational force the actuators produce (eq. 21)."""
        Bu = reduced_input(mm, self.reduced.S, u)
        return self.Jbar.T @ (Bu if self.free is None else Bu[self.free])


def operational_space(mm: MobileManipulator, data: RobotData, free: slice | None = None) -> OperationalSpace:
    """Λ = (J Q⁻¹ Jᵀ)⁻¹, J̄ = Q⁻¹JᵀΛ, μ = J̄ᵀf − Λ J̇η, ν = J̄ᵀg (Tanner 2001 eq. 21) at data's state (full
    evaluation).

    free : optional slice of moving reduced speeds (see :func:`forward_dynamics`); J, J̄ then have
        only those columns/rows and Λ is the end-effector inertia with the others locked.
    """
    _require_full(data, "operational_space")
    J, Q, f, g = data.J, data.Q, data.f, data.g
    if free is not None:
        J, Q = np.ascontiguousarray(J[:, free]), np.ascontiguousarray(Q[free, free])
        f, g = np.ascontiguousarray(f[free]), np.ascontiguousarray(g[free])
    jdot_eta = np.concatenate([data.ee_a, data.ee_al])  # J̇η = J̇_pin v + J_pin Ṡη
    n = len(f)
    Lam, Jbar, mu, nu = np.empty((6, 6)), np.empty((n, 6)), np.empty(6), np.empty(6)
    info = operational_space_kernel(Q, J, f, g, jdot_eta, Lam, Jbar, mu, nu)
    if info:
        raise FloatingPointError("operational space: " + ("Q not positive definite" if info == 1 else
                                                          "J Q⁻¹ Jᵀ singular (end-effector Jacobian rank < 6)"))
    return OperationalSpace(J, jdot_eta, Lam, Jbar, mu, nu, reduced_dynamics(mm, data), free)


def _world_force_at(oMi: pin.SE3, f_local: pin.Force, point: np.ndarray) -> np.ndarray:
    """A spatial force given in joint frame i → [force; moment about ``point``], world axes."""
    fw = oMi.act(f_local)  # world axes, moment about the world origin
    return np.concatenate([fw.linear, fw.angular - np.cross(point, fw.linear)])


def mount_wrench(mm: MobileManipulator, data: RobotData, eta_dot: np.ndarray,
                 ee_wrench: np.ndarray | None = None) -> np.ndarray:
    """[F^mm; T^mm]: the wrench the manipulator exerts on the platform (Tanner 2001 eqs. 6–10) at data's state.

    World axes, moment about point mm [N, N m].  Includes the arm's link 0 (rigidly
    mounted), all moving links, and the end-effector load; computed by RNEA at the
    actual acceleration v̇ = S η̇ + Ṡ η.  (Runs its own RNEA pass in ``data.pin``.)
    """
    model, pd = mm.model, data.pin
    qp, v = data.q_pin, data.v
    a = data.S @ eta_dot + data.sdot_eta
    fext = None
    if ee_wrench is not None and mm.n_arm:
        pin.forwardKinematics(model, pd, qp)
        pin.updateFramePlacement(model, pd, mm.ee_frame)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        jee = model.frames[mm.ee_frame].parentJoint
        p_ee = pd.oMf[mm.ee_frame].translation
        # world wrench at the ee point → spatial force at world origin → joint frame
        f_o = pin.Force(ee_wrench[:3], ee_wrench[3:] + np.cross(p_ee, ee_wrench[:3]))
        fext[jee] = pd.oMi[jee].actInv(f_o)
    if fext is None:
        pin.rnea(model, pd, qp, v, a)
    else:
        pin.rnea(model, pd, qp, v, a, fext)
    pin.updateFramePlacement(model, pd, mm.mount_frame)
    p_mm = pd.oMf[mm.mount_frame].translation
    on_arm = np.zeros(6)
    if mm.n_arm:
        j1 = mm.arm_first_joint
        on_arm += _world_force_at(pd.oMi[j1], pd.f[j1], p_mm)
    I0 = mm.link0_inertia
    vb, ab = pd.v[mm.base_joint], pd.a_gf[mm.base_joint]
    f0 = I0 * ab + vb.cross(I0 * vb)
    on_arm += _world_force_at(pd.oMi[mm.base_joint], f0, p_mm)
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
    normal_map: np.ndarray | None = None   # (w, 3) least-norm normals per [F_z, M_x, M_y] (the normals' solve)


@dataclass
class GroundGeometry:
    """What the ground reactions need at one state (``RobotData.ground``; computed once per evaluation).

    contact_points, headings, axles (w, 3) world [m, -]; A (2w, nv) the rolling constraints; Ag, dAg (6, nv)
    the centroidal map and its time variation (ḣ_G = Ag v̇ + dAg v); com (3,) [m]; normal_map (w, 3): the
    least-norm normal forces per [F_z, M_x, M_y] about the mass center; multipliers {braked: (P, rows)}."""

    contact_points: np.ndarray
    headings: np.ndarray
    axles: np.ndarray
    A: np.ndarray
    Ag: np.ndarray
    dAg: np.ndarray
    com: np.ndarray
    normal_map: np.ndarray
    multipliers: dict


def _ground_geometry(mm: MobileManipulator, data: RobotData) -> GroundGeometry:
    if data.ground is not None:
        return data.ground
    model, pd = mm.model, data.pin
    Jw, centers, axles = wheel_frames(mm, data)
    pin.computeCentroidalMapTimeVariation(model, pd, data.q_pin, data.v)
    nw = len(mm.wheels)
    com = pd.com[0].copy()
    A, heads, pts, normal_map = np.empty((2 * nw, mm.nv)), np.empty((nw, 3)), np.empty((nw, 3)), np.empty((nw, 3))
    ground_geometry_kernel(Jw, centers, axles, mm.wheel_radius, com, A, heads, pts, normal_map)
    data.ground = GroundGeometry(pts, heads, axles, A, np.ascontiguousarray(pd.Ag), np.ascontiguousarray(pd.dAg),
                                 com, normal_map, {})
    return data.ground


def _multipliers(mm: MobileManipulator, geo: GroundGeometry, braked: bool):
    """(P, rows): λ = P r[rows] least-norm multipliers of the rolling constraints from the generalized-force rows
    the contact forces reach (base twist, spins unless ``braked``, castor swivels)."""
    if braked not in geo.multipliers:
        spins = [] if braked else [wi.spin_v for wi in mm.wheels]
        rows = np.array([0, 1, 2] + spins + [wi.swivel_v for wi in mm.wheels if wi.swivel_v >= 0], dtype=np.int64)
        geo.multipliers[braked] = (pinv_kernel(np.ascontiguousarray(geo.A[:, rows].T)), rows)
    return geo.multipliers[braked]


def wheel_ground_reactions(mm: MobileManipulator, data: RobotData, eta_dot: np.ndarray, u: np.ndarray,
                           ee_wrench: np.ndarray | None = None, braked: bool = False) -> GroundReactions:
    """Every wheel's ground reaction (longitudinal, lateral, normal) at data's state (full evaluation) with
    reduced accelerations η̇, efforts u and end-effector load W.

    Tangential parts are the multipliers of the rolling constraints: M v̇ + h − τ − J_eeᵀW
    = Aᵀλ over the rows the contact forces reach (base twist, spins, castor swivels;
    steering rows also carry the linkage and are left out; ``braked``: the wheels are locked, their
    spin rows carry the brake torques and are left out too).  Normal forces close the
    whole robot's vertical force and horizontal moment balance, dḣ_G = m g + Σ F_j + W_ee
    (Pinocchio's centroidal map: ḣ_G = Ag v̇ + dAg v).  With more than three wheels, or redundant lateral
    constraints, the split is statically indeterminate and the least-norm one is returned.
    The state-only part (contacts, A, pseudo-inverses, centroidal map) is computed once per evaluation; the
    rest is one compiled call (``kernels.ground_reactions_kernel``).
    """
    _require_full(data, "wheel_ground_reactions")
    geo = _ground_geometry(mm, data)
    P, rows = _multipliers(mm, geo, braked)
    loaded = ee_wrench is not None and mm.n_arm > 0
    W = np.ascontiguousarray(ee_wrench, dtype=float) if loaded else np.zeros(6)
    J = ee_jacobian(mm, data) if loaded else _NO_JACOBIAN
    p_ee = data.ee_p if mm.n_arm else np.zeros(3)
    nw = len(mm.wheels)
    lon, lat, normal, dhg, residual = np.empty(nw), np.empty(nw), np.empty(nw), np.empty(6), np.empty(6)
    ground_reactions_kernel(data.S, data.M, data.bias, data.sdot_eta, data.v, mm.actuators.joint,
                            np.ascontiguousarray(u, dtype=float), J, W, np.ascontiguousarray(eta_dot, dtype=float),
                            P, rows, geo.headings, geo.axles, geo.contact_points, geo.com, geo.Ag, geo.dAg,
                            geo.normal_map, mm.mass * mm.model.gravity.linear, p_ee, lon, lat, normal, dhg, residual)
    return GroundReactions(lon, lat, normal, geo.contact_points, geo.headings, residual, P, rows, geo.com, dhg,
                           p_ee.copy(), geo.normal_map)


def kinetic_energy(mm: MobileManipulator, data: RobotData) -> float:
    """Kinetic energy ½ vᵀ M v [J] with v = S η, at data's state."""
    return float(0.5 * data.v @ (data.M @ data.v))


def potential_energy(mm: MobileManipulator, data: RobotData) -> float:
    """Gravitational potential energy Σ m_i g z_ci [J] (zero at z = 0 of ``world``) at data's configuration."""
    return float(pin.computePotentialEnergy(mm.model, data.pin, data.q_pin))


@dataclass(frozen=True)
class FrameMotion:
    """Pose, twist and classical acceleration of a frame (world axes, at the frame's origin)."""

    p: np.ndarray    # (3,) position [m]
    R: np.ndarray    # (3,3) world ← ee
    v: np.ndarray    # (3,) [m/s]
    w: np.ndarray    # (3,) [rad/s]
    a: np.ndarray    # (3,) [m/s²]
    al: np.ndarray   # (3,) [rad/s²]


def ee_motion(mm: MobileManipulator, data: RobotData, eta_dot: np.ndarray | None = None) -> FrameMotion:
    """End-effector motion at data's state (full evaluation): v_ee = J η, a_ee = J η̇ + J̇ η (zero η̇ if not
    given); new arrays."""
    _require_full(data, "ee_motion")
    a, al = data.ee_a.copy(), data.ee_al.copy()
    if eta_dot is not None:
        Jed = data.J @ eta_dot
        a += Jed[:3]
        al += Jed[3:]
    return FrameMotion(data.ee_p.copy(), data.ee_R.copy(), data.ee_v.copy(), data.ee_w.copy(), a, al)
