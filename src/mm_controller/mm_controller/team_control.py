"""Centralized augmented-object controller for a team carrying one object (Tanner 2001 §4, eqs. 21 and 23).

Every control step, from the robots' states (q_k, η_k):

1. Desired grasp motion.  The task gives the object frame's pose, twist and acceleration; each grasp rides
   rigidly on it (offset and orientation from the start): P_d,k, Ṗ_d,k, P̈_d,k.
2. Global operational space.  Commanded grasp accelerations a*_k = P̈_d,k + K_d ė_k + K_p e_k (position
   error and rotation-vector error, world axes), and the augmented-object model (eq. 23, read as in
   docs/equations.md, co-rotated) gives F⊕ = Λ⊕ a* + μ⊕ + ν⊕ − F_g, with F_g the object's weight condensed
   at the grasps (Ψᵀ f_g).  Block k of F⊕ is robot k's operational force F_k: its own Λ_k a*_k + μ_k + ν_k
   plus its share of the object's inertia and weight (the object's elastic and damping terms are not fed
   forward, see ``CarryController.__init__``).
3. Redundancy.  Γ_k = J_kᵀ F_k + N_kᵀ Γ0_k in the reduced coordinates η (eq. 20), N_k = I − J̄_k J_k the
   dynamically consistent null space.  Γ0_k = Q_k η̇0_k + f_k + g_k drives the base: its mobility speed
   towards the formation's speed, its steering towards the angle of the formation's curvature at the robot's
   rear axle, with path-tracking feedback, and holds the arm posture in what is left.
4. Force distribution.  The object's share of F⊕ (what each grasp must exert on the object) is the nominal
   G_nom of the distribution QP (force_distribution.py), which keeps the wheels loaded, inside friction, the
   grasps within their force limit, the object's elements below their von Mises limit (linearized at the
   object's current state) and the actuators within their limits; F_k = Λ_k a*_k + μ_k + ν_k + G_k.
5. Actuators.  u_k solves B_k u_k = Γ_k (least norm: redundant drive wheels share the torque).

The bases follow the object on paths their rolling constraints allow: the formation frame F moves along the
task's path and every robot's rear-axle midpoint keeps its place in F (trajectory.CarryTask).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mm_dynamics.geometry import cross3
from mm_dynamics.dynamics import operational_space, reduced_input_matrix, wheel_ground_reactions
from mm_dynamics.kernels import pinv_kernel
from mm_dynamics.model import MobileManipulator
from mm_dynamics.state import RobotData

from .augmented import augmented_object_model, object_rotation
from .force_distribution import RobotLimits, StressLimits, distribute, object_wrench_map
from .stability import normal_force_sensitivity
from .trajectory import CarryTask, quintic


@dataclass(frozen=True)
class CarryGains:
    """Grasp-space gains [1/s², 1/s] (acceleration units: the model scales them), base and posture gains."""

    kp: float = 100.0            # grasp position and orientation
    kd: float = 20.0
    k_speed: float = 2.0         # mobility speed [1/s]
    kp_steer: float = 25.0       # steering angle [1/s²]
    kd_steer: float = 10.0       # [1/s]
    k_along: float = 1.0         # path tracking: along-track error → speed [1/s]
    k_lateral: float = 1.0       # lateral error → curvature [1/m²]
    k_heading: float = 2.0       # heading error → curvature [1/m]
    k_turn: float = 1.0          # differential drive: heading error → yaw rate, also at rest [1/s]
    kp_posture: float = 4.0      # arm posture in the null space [1/s²]
    kd_posture: float = 4.0
    steer_limit: float = 0.8     # [rad]


@dataclass
class RobotTaskFrame:
    """What the controller keeps of robot k: its model, the grasp's place on the object, the rear-axle
    midpoint's place in the formation frame, the steering geometry and the arm posture."""

    mm: MobileManipulator
    r_grasp: np.ndarray        # grasp point in the object frame at the start [m]
    R_grasp: np.ndarray        # end-effector orientation relative to the object's at the start
    axle_in_F: np.ndarray      # rear-axle midpoint in F [m] (x, y)
    axle_in_v: float           # x of the rear-axle midpoint in {v} [m]
    wheelbase: float           # car-like: [m] from the rear axle to the steered wheel(s); 0 for differential drive
    q_arm0: np.ndarray         # posture [rad]
    wheel_y: tuple = ()        # differential drive: lateral position [m] of the wheel of each mobility speed
    u_max: np.ndarray | None = None   # actuator effort limits [N m] (inf where none is known)
    n_min: np.ndarray | None = None   # wheel normal-force floor N_min [N] (set from the static start)
    n_floor: np.ndarray | None = None  # what the QP keeps: N_min + the cushion [N]


def rear_axle_point(r: RobotTaskFrame, q: np.ndarray) -> np.ndarray:
    """(x, y) [m, world] of robot r's rear-axle midpoint (drive axle for differential drive) at seed
    coordinates q: the point that keeps its place in the formation frame."""
    return np.array([q[0] + math.cos(q[2]) * r.axle_in_v, q[1] + math.sin(q[2]) * r.axle_in_v])


@dataclass(frozen=True)
class DistributionSettings:
    """The force-distribution QP (force_distribution.py): N_min as a fraction of each wheel's static load,
    the object's grasp-force limit [N], an internal-force setpoint [N] (tension between each grasp and the
    grasps' centroid, ramped in over the task's initial hold) and which constraint groups are on."""

    n_min_fraction: float = 0.10
    grasp_force_limit: float | None = None
    internal_force: float = 0.0
    enabled: dict | None = None
    cushion: float = 0.05            # the QP keeps N ≥ N_min + 5 % of static, |F_t| ≤ 0.95 η N and von Mises ≤
                                     # 95 % of the limit: room for the one control step its linearization lags
                                     # the motion and for the quasi-static stress model's error (measured ≈ 1 %
                                     # at rest, ≤ 3 % in the turns of two_mm_beam_mixed)


class CarryController:
    """u_k for every robot (order of ``robots``) at time t from their states; see the module docstring.

    condensed : (M0, C0, K0) of the object at the grasps (grasp order = robot order, world axes at the start)
    f_grasp_gravity : (6m, 3) the object's weight condensed at the grasps per unit gravity along the reference
        axes x, y, z (Ψᵀ f_g(e_i)) [N, N m per m/s²]: as the object turns, its weight's share of every grasp
        (moments of the overhangs included) turns with it — F_g = R̄ Ψᵀ f_g(R_oᵀ g)
    p_ref, R_ref : grasp positions / orientations at the start (the condensation's reference)
    stress : mm_object_fem.limits.StressSensitivity (grasp order = robot order) for the QP's stress
        constraint; None: no stress limit
    """

    def __init__(self, robots: list[RobotTaskFrame], condensed, f_grasp_gravity: np.ndarray,
                 p_ref: np.ndarray, R_ref: np.ndarray, task: CarryTask, gains: CarryGains = CarryGains(),
                 distribution: DistributionSettings | None = DistributionSettings(), stress=None) -> None:
        self.robots, self.task, self.gains, self.distribution = robots, task, gains, distribution
        self.stress = stress
        self.last_G = None
        self.last_distribution = None
        self.bound = {}   # constraint group -> first time [s] it was active (which limits shaped the run)
        # only the object's inertia (M0) and weight are fed forward: a sampled cancellation of its elastic
        # and damping forces (K0 δP, C0 Ṗ; K0 of the beam's grasp-to-grasp tie ~ 10⁶ N/m) at the control rate
        # destabilizes the loop (measured: the two_mm_beam carry diverges within 0.6 s with them, and with every
        # feedback gain at zero); the stiff tie is left to act passively.
        self.M0 = condensed[0]
        self.C0 = np.zeros_like(condensed[1])
        self.K0 = np.zeros_like(condensed[2])
        self.f_g = np.asarray(f_grasp_gravity, float)
        self.gravity = np.array([0.0, 0.0, -9.81])
        self.p_ref, self.R_ref = np.asarray(p_ref, float), np.asarray(R_ref, float)

    def object_pose(self, datas: list[RobotData]) -> tuple[np.ndarray, np.ndarray]:
        """The object frame's pose (p [m], R world ← object) implied by the robots' grasps (rigid grasp offsets,
        the chordal mean of the grasp rotations) at their states (evaluated, full level)."""
        Ro = object_rotation(np.array([d.ee_R for d in datas]), self.R_ref)
        R = Ro @ self.task.R_o0
        p = np.mean([d.ee_p - R @ r.r_grasp for d, r in zip(datas, self.robots)], axis=0)
        return p, R

    # -------------------------------------------------------------- per robot pieces
    def desired_grasp(self, r: RobotTaskFrame, o):
        """(p, R, v, w, a, al) of robot r's grasp when the object frame moves with ``o`` (the task's
        ``object_motion`` at the instant)."""
        rw = o.R @ r.r_grasp
        wxr = cross3(o.w, rw)
        return (o.p + rw, o.R @ r.R_grasp, o.v + wxr, o.w,
                o.a + cross3(o.al, rw) + cross3(o.w, wxr), o.al)

    def _base_reference(self, r: RobotTaskFrame, formation, q: np.ndarray):
        """Base references for following the robot's place in the formation.

        Car-like (one mobility speed, a steering group): (ξ_ref, ξ̇_ff, φ_ref) [m/s, m/s², rad] — the rear-axle
        speed and the steering angle of the commanded curvature (bicycle model; Ackermann couplings map the
        group angle to the wheels).  Differential drive (one rolling speed per side): (ξ_ref (2,), ξ̇_ff (2,),
        None) — wheel speeds v ± ω y_wheel for the commanded axle speed v and yaw rate ω, which can also turn
        the heading at rest."""
        g = self.gains
        F = formation
        # scalar arithmetic on purpose (a handful of 3-vectors: numpy's per-call overhead would dominate)
        (r00, r01, _), (r10, r11, _), _ = F.R.tolist()
        fx, fy = r.axle_in_F[0], r.axle_in_F[1]
        rx, ry = r00 * fx + r01 * fy, r10 * fx + r11 * fy        # rax = R_F [x_F, y_F, 0] (horizontal)
        vx, vy, _ = F.v.tolist()
        ax_, ay_, _ = F.a.tolist()
        wz, alz = float(F.w[2]), float(F.al[2])
        v_ax = (vx - wz * ry, vy + wz * rx)                      # v + ω × rax (ω vertical)
        a_ax = (ax_ - alz * ry - wz * wz * rx, ay_ + alz * rx - wz * wz * ry)
        # the robot follows its own rear-axle point's path, heading along that point's velocity (which turns
        # away from F's heading by atan(ω x_off / v) for a robot ahead of or behind F's lateral line; the arm
        # takes up the difference); at rest it keeps F's heading
        speed = math.hypot(v_ax[0], v_ax[1])
        if speed > 1e-3:
            hx, hy = v_ax[0] / speed, v_ax[1] / speed
            yaw_rate = (v_ax[0] * a_ax[1] - v_ax[1] * a_ax[0]) / (speed * speed)
        else:
            hx, hy, yaw_rate = r00, r10, wz
        xi_ff = v_ax[0] * hx + v_ax[1] * hy
        xi_dot_ff = a_ax[0] * hx + a_ax[1] * hy
        kappa_ff = yaw_rate / xi_ff if abs(xi_ff) > 1e-6 else 0.0
        # tracking errors of the rear-axle midpoint in the robot's frame
        th = float(q[2])
        c, s = math.cos(th), math.sin(th)
        px, py = rear_axle_point(r, q)
        ex, ey = float(F.p[0]) + rx - px, float(F.p[1]) + ry - py
        e_along, e_lat = c * ex + s * ey, -s * ex + c * ey
        yaw_d = math.atan2(hy, hx)
        e_th = math.atan2(math.sin(yaw_d - th), math.cos(yaw_d - th))
        xi_ref = xi_ff * math.cos(e_th) + g.k_along * e_along
        if not r.wheelbase:  # differential drive
            w_ref = yaw_rate + abs(xi_ff) * g.k_lateral * e_lat + g.k_heading * abs(xi_ff) * math.sin(e_th) \
                + g.k_turn * math.sin(e_th)
            ys = np.array(r.wheel_y)
            return xi_ref - w_ref * ys, xi_dot_ff - alz * ys, None
        kappa = kappa_ff + g.k_lateral * e_lat + g.k_heading * math.sin(e_th)
        moving = abs(xi_ff) > 1e-3
        phi = math.atan(r.wheelbase * kappa) if moving else math.atan(r.wheelbase * kappa_ff)
        return xi_ref, xi_dot_ff, min(max(phi, -g.steer_limit), g.steer_limit)

    def __call__(self, t: float, states: list[tuple[RobotData, np.ndarray, np.ndarray]]) -> list[np.ndarray]:
        """states: per robot (data, η̇, W): data evaluated at its state (q, η) (``mm_dynamics.state.evaluate``,
        full level), the last reduced acceleration and end-effector load (the wrist force-torque reading), which
        the safety constraints linearize about."""
        g = self.gains
        m = len(self.robots)
        osps, a_star = [], np.zeros(6 * m)
        p_now, R_now, Pdot = np.zeros((m, 3)), np.zeros((m, 3, 3)), np.zeros(6 * m)
        F = self.task.formation(t)[0]
        o = self.task.object_motion(t, F)
        for k, (r, st) in enumerate(zip(self.robots, states)):
            d = st[0]
            osp = operational_space(r.mm, d)
            pd, Rd, vd, wd, ad, ald = self.desired_grasp(r, o)
            e_p, e_r = pd - d.ee_p, pin.log3(Rd @ d.ee_R.T)
            a_star[6 * k:6 * k + 3] = ad + g.kd * (vd - d.ee_v) + g.kp * e_p
            a_star[6 * k + 3:6 * k + 6] = ald + g.kd * (wd - d.ee_w) + g.kp * e_r
            p_now[k], R_now[k] = d.ee_p, d.ee_R
            Pdot[6 * k:6 * k + 3], Pdot[6 * k + 3:6 * k + 6] = d.ee_v, d.ee_w
            osps.append(osp)
        Ro = object_rotation(R_now, self.R_ref)
        F_grav = (self.f_g @ (Ro.T @ self.gravity)).reshape(2 * m, 3) @ Ro.T   # R̄ Ψᵀ f_g(R_oᵀ g), per 3-block
        aug = augmented_object_model(self.M0, self.C0, self.K0, self.p_ref, self.R_ref, p_now, R_now, Pdot,
                                     [(o.Lambda, o.mu, o.nu, np.zeros(6)) for o in osps], F_i=F_grav.ravel(),
                                     R_o=Ro)
        F_all = aug.Lambda @ a_star + aug.mu + aug.nu - aug.F
        own = np.concatenate([o.Lambda @ a_star[6 * k:6 * k + 6] + o.mu + o.nu for k, o in enumerate(osps)])
        G_nom = F_all - own  # the object's share: what each grasp must exert on the object
        maps = [self._actuator_map(r, osps[k], st[0], F) for k, (r, st) in enumerate(zip(self.robots, states))]
        if self.distribution is not None:
            G = self._distribute(p_now, G_nom, own, maps, states, t, self._stress_limits(Ro))
        else:
            G = G_nom
        self.last_G = G
        return [Bp @ (JT @ (own[6 * k:6 * k + 6] + G[6 * k:6 * k + 6])) + null for k, (Bp, JT, null) in enumerate(maps)]

    def _stress_limits(self, Ro: np.ndarray) -> StressLimits | None:
        """The object's von Mises stress, predicted by its quasi-static model (StressSensitivity) and
        linearized about the last commanded distribution, like the robots' constraints (a bound moving with the
        measured wrenches makes an oscillating fixed-point loop)."""
        if self.stress is None or self.distribution is None:
            return None
        m = len(self.robots)
        G = self.last_G if self.last_G is not None else (self.stress.G_ref.reshape(2 * m, 3) @ Ro.T).ravel()
        vm, A = self.stress.linearized(G, Ro)
        return StressLimits(vm, A, G, (1.0 - self.distribution.cushion) * self.stress.limit)

    def _distribute(self, p_now, G_nom, own, maps, states, t: float, stress: StressLimits | None) -> np.ndarray:
        cfg = self.distribution
        center = p_now.mean(axis=0)
        A = object_wrench_map(p_now, center)
        if cfg.internal_force:
            # the setpoint ramps in over the initial hold (a step of internal force would jolt the bases)
            f_int = cfg.internal_force * quintic(t / max(self.task.hold, 1e-9))[0]
            d = p_now - center
            raw = np.zeros((len(d), 6))
            raw[:, :3] = (f_int / np.sqrt((d * d).sum(axis=1)))[:, None] * d
            raw = raw.ravel()
            # internal: no net wrench on the object (A has full row rank: A⁺ = Aᵀ(AAᵀ)⁻¹)
            G_nom = G_nom + raw - A.T @ np.linalg.solve(A @ A.T, A @ raw)
        limits = []
        for k, (r, st) in enumerate(zip(self.robots, states)):
            data, ed = st[0], st[1]
            # linearize about the last commanded distribution (the measured load lags it by a step, and a
            # constraint bound moving with the measurement makes an oscillating fixed-point loop)
            if self.last_G is not None:
                W0 = -self.last_G[6 * k:6 * k + 6]
            else:
                W0 = st[2]
            Bp, JT, null = maps[k]
            U = Bp @ JT
            u0 = U @ (own[6 * k:6 * k + 6] - W0) + null
            gr = wheel_ground_reactions(r.mm, data, ed, u0, W0)
            D = normal_force_sensitivity(gr)
            if r.n_min is None:
                r.n_min = cfg.n_min_fraction * gr.normal  # the static start sets N_min
                r.n_floor = r.n_min + cfg.cushion * gr.normal
            # tangential forces: λ = P resid[rows], resid = rnea − joint(u) − J_eeᵀ W with W = −G, u = u⁰ + U ΔG
            rows = gr.multiplier_rows
            T = gr.multiplier_map @ (data.J_pin.T[rows] - (r.mm.actuators.joint @ U)[rows])
            tang = np.empty(2 * len(gr.normal))
            tang[0::2], tang[1::2] = gr.longitudinal, gr.lateral
            limits.append(RobotLimits(gr.normal, D, r.n_floor, tang, T,
                                      (1.0 - cfg.cushion) * r.mm.spec.platform.friction, u0, U, r.u_max, W0))
        sol = distribute(A, A @ G_nom, G_nom, limits, cfg.grasp_force_limit, cfg.enabled, stress, G_prev=self.last_G)
        self.last_distribution = sol
        for grp, on in sol.active.items():
            if on:
                self.bound.setdefault(grp, t)
        return sol.G

    def _actuator_map(self, r: RobotTaskFrame, osp, data: RobotData, formation):
        """(B⁺, Jᵀ, B⁺Nᵀ Γ0): u = B⁺Jᵀ F + B⁺Nᵀ Γ0 for an operational force F; ``formation``: the task's
        formation-frame motion at the instant."""
        g = self.gains
        mm, q, eta = r.mm, data.q, data.eta
        rd = osp.reduced
        n = mm.n_eta
        xi_ref, xi_dot_ff, phi_ref = self._base_reference(r, formation, q)
        ed0 = np.zeros(n)
        nm = mm.n_mobility
        ed0[:nm] = np.asarray(xi_dot_ff) + g.k_speed * (np.asarray(xi_ref) - eta[:nm])
        for j in range(mm.n_groups):
            ie, iq = mm.n_mobility + j, 3 + j
            ed0[ie] = g.kp_steer * (phi_ref - q[iq]) - g.kd_steer * eta[ie]
        ed0[mm.eta_arm0:] = g.kp_posture * (r.q_arm0 - q[mm.seed_arm0:]) - g.kd_posture * eta[mm.eta_arm0:]
        Gam0 = rd.Q @ ed0 + rd.f + rd.g
        N_T = np.eye(n) - osp.J.T @ osp.Jbar.T
        Bp = pinv_kernel(reduced_input_matrix(mm, rd.S))  # least norm: redundant drive wheels share the torque
        return Bp, osp.J.T, Bp @ (N_T @ Gam0)
