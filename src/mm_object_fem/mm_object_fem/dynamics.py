"""Implicit time integration of the object: generalized-α (Chung & Hulbert 1993) with Newton iterations.

Equation of motion (seed 001 eq. 22 with co-rotational internal forces):
    M a + f_el(x) + f_d(x, v) = f_g + f_grasp,
nodal rotations (6-DOF nodes) obey J_w α + ω × J_w ω = moments, J_w = R J_body Rᵀ.

Parameters from the user's ρ∞ ∈ [0, 1]: α_m = (2ρ∞ − 1)/(ρ∞ + 1), α_f = ρ∞/(ρ∞ + 1),
γ = ½ − α_m + α_f, β = ¼(1 − α_m + α_f)²  (second order, unconditionally stable for linear
problems; ρ∞ = 1 is non-dissipative, smaller values damp the highest frequencies).
Nonlinear residual with α-weighted forces:
    M[(1−α_m) a_{n+1} + α_m a_n] + (1−α_f) g_{n+1} + α_f g_n = 0,   g = f_el + f_d − f_ext.
Rotations use the spatial (world-axis) form: Δθ = h ω_n + h²(½−β) α_n + h²β α_{n+1},
R_{n+1} = exp([Δθ]×) R_n.

Grasps: grasped nodes follow the end-effector frame rigidly (prescribed motion).  Their
equations give the reaction = the wrench the grasp exerts on the object, returned per grasp
as [force; moment about the grasp point] in world axes.

Factorization reuse: the Newton matrix (1−α_m)M + (1−α_f)(γhC + βh²K) is factorized once and
reused while Newton converges within ``reuse_iterations``; otherwise it is rebuilt from the
current tangent (a deterministic rule: same inputs, same sequence of factorizations).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .grasp import grasp_dofs, skew
from .model import GRAVITY, FEObject


def rotation_exp(theta: np.ndarray) -> np.ndarray:
    """Rodrigues: exp([θ]×) for θ (..., 3) → (..., 3, 3)."""
    theta = np.asarray(theta, float)
    ang = np.linalg.norm(theta, axis=-1)[..., None, None]
    K = np.zeros(theta.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -theta[..., 2], theta[..., 1], -theta[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = theta[..., 2], -theta[..., 1], theta[..., 0]
    small = ang < 1e-8
    s = np.where(small, 1.0 - ang**2 / 6.0, np.sin(ang) / np.where(small, 1.0, ang))
    c = np.where(small, 0.5 - ang**2 / 24.0, (1.0 - np.cos(ang)) / np.where(small, 1.0, ang**2))
    return np.eye(3) + s * K + c * (K @ K)


@dataclass
class GraspMotion:
    """Pose, twist and acceleration of the frame a grasp is tied to (world axes).

    p : (3,) position of the grasp point [m]; Rg : (3,3) rotation (world ← grasp, identity = the
    object's reference orientation); v, w : linear [m/s] and angular [rad/s] velocity;
    a, al : linear [m/s²] and angular [rad/s²] acceleration.
    """

    p: np.ndarray
    Rg: np.ndarray
    v: np.ndarray
    w: np.ndarray
    a: np.ndarray
    al: np.ndarray


@dataclass
class ObjectState:
    t: float
    x: np.ndarray            # (N,3) positions [m]
    v: np.ndarray            # (N,3) [m/s]
    a: np.ndarray            # (N,3) [m/s²]
    R: np.ndarray | None = None   # (N,3,3) nodal orientations (6-DOF nodes)
    w: np.ndarray | None = None   # (N,3) [rad/s]
    al: np.ndarray | None = None  # (N,3) [rad/s²]
    g: np.ndarray | None = None   # residual forces f_el + f_d − f_ext at this state (ndof,)
    a_prev: np.ndarray | None = None  # packed accelerations of the previous step (Newton predictor)
    inertia: np.ndarray | None = None  # M a (+ J_w α + ω × J_w ω) at this state (ndof,)


@dataclass
class StepInfo:
    iterations: int
    refactorized: bool
    grasp_wrenches: dict[str, np.ndarray] = field(default_factory=dict)


GraspFn = Callable[[float], dict[str, GraspMotion]]


class GeneralizedAlpha:
    """Fixed-step generalized-α integrator of one :class:`FEObject`.

    Parameters
    ----------
    obj : FEObject
    dt : step [s]
    rho_inf : spectral radius at infinity (default: the object's ``integration.rho_inf``)
    grasped : names of grasps whose nodes follow prescribed frames (see :meth:`step`)
    gravity : (3,) [m/s²]
    tol : Newton tolerance on the residual relative to the load scale (never below the round-off
        floor 256 ε max(diag K0) max|X|)
    """

    def __init__(self, obj: FEObject, dt: float, rho_inf: float | None = None, grasped: tuple[str, ...] = (),
                 gravity: np.ndarray = GRAVITY, tol: float = 1e-7, max_iter: int = 30,
                 reuse_iterations: int = 6) -> None:
        self.obj, self.dt = obj, float(dt)
        rho = obj.spec.rho_inf if rho_inf is None else rho_inf
        self.am = (2.0 * rho - 1.0) / (rho + 1.0)
        self.af = rho / (rho + 1.0)
        self.gamma = 0.5 - self.am + self.af
        self.beta = 0.25 * (1.0 - self.am + self.af) ** 2
        self.tol, self.max_iter, self.reuse = tol, max_iter, reuse_iterations
        d = obj.dofs_per_node
        self.d = d
        self.grasped = tuple(grasped)
        self._grasp_dof_sets = [grasp_dofs(obj, n) for n in self.grasped]
        fixed = np.concatenate(self._grasp_dof_sets) if grasped else np.zeros(0, int)
        self.fixed = np.sort(fixed)
        self.free = np.setdiff1d(np.arange(obj.ndof), self.fixed)
        self.f_gravity = obj.gravity_force(gravity)
        self.M = obj.M.tocsr()
        self.Mff = self.M[self.free][:, self.free].tocsc()
        if obj.dofs_per_node == 6:  # translational block only; rotations use the current J_w
            keep = np.zeros(obj.ndof)
            keep[obj.translation_dofs().ravel()] = 1.0
            self.M_lin = (sp.diags(keep) @ self.M @ sp.diags(keep)).tocsr()
        else:
            self.M_lin = self.M
        self.J_body = obj.group.rotary_inertia_body() if d == 6 else None
        self.mat = obj.spec.material
        self._lu = None
        self._stale = False
        self.factorizations = 0
        n = obj.n_nodes
        self.tdofs = obj.translation_dofs().ravel()
        self.rdofs = (np.arange(n)[:, None] * d + 3 + np.arange(3)[None, :]).ravel() if d == 6 else None
        self._grasp_spec = {g.name: g for g in obj.spec.grasps}
        # round-off floor of the residual: forces come from positions, so |δf| ~ ε K |x|
        extent = max(float(np.abs(obj.nodes0).max()), 1.0)
        self.force_floor = 256 * np.finfo(float).eps * float(np.abs(obj.group.stiffness_matrix().diagonal()).max()) * extent

    # ---------------------------------------------------------------- helpers
    def _pack(self, lin: np.ndarray, ang: np.ndarray | None) -> np.ndarray:
        out = np.zeros(self.obj.ndof)
        out[self.tdofs] = lin.ravel()
        if self.d == 6:
            out[self.rdofs] = ang.ravel()
        return out

    def _unpack(self, vec: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        lin = vec[self.tdofs].reshape(-1, 3)
        ang = vec[self.rdofs].reshape(-1, 3) if self.d == 6 else None
        return lin, ang

    def _forces(self, s: ObjectState, f_ext: np.ndarray, tangent: bool = False):
        fi = self.obj.group.internal_forces(s.x, s.v, s.R, s.w, alpha=self.mat.alpha, beta=self.mat.beta,
                                            tangent=tangent)
        return fi.f_elastic + fi.f_damping - f_ext, fi

    def _inertia(self, s: ObjectState) -> np.ndarray:
        """M a (+ J_w α + ω × J_w ω on rotational DOFs)."""
        if self.d == 3:
            return self.M @ s.a.ravel()
        out = self.M_lin @ self._pack(s.a, s.al)
        Jw = np.einsum("nij,njk,nlk->nil", s.R, self.J_body, s.R)
        mom = np.einsum("nij,nj->ni", Jw, s.al) + np.cross(s.w, np.einsum("nij,nj->ni", Jw, s.w))
        out[self.rdofs] = mom.ravel()
        return out

    def _apply_grasps(self, s: ObjectState, motions: dict[str, GraspMotion]) -> None:
        """Set positions/velocities/accelerations (and orientations) of grasped nodes from their frames."""
        for name in self.grasped:
            gm = motions[name]
            P0 = np.asarray(self._grasp_spec[name].point)
            idx = self.obj.grasp_nodes[name]
            r = (self.obj.nodes0[idx] - P0) @ gm.Rg.T
            wr = r @ skew(gm.w).T  # ω × r for every row (np.cross is slow on small arrays)
            s.x[idx] = gm.p + r
            s.v[idx] = gm.v + wr
            s.a[idx] = gm.a + r @ skew(gm.al).T + wr @ skew(gm.w).T
            if self.d == 6:
                s.R[idx] = gm.Rg
                s.w[idx] = gm.w
                s.al[idx] = gm.al

    def _factorize(self, s: ObjectState, fi) -> None:
        """LU of the Newton matrix (1−α_m)M(+J_w) + (1−α_f)(γhC + βh²K) on the free DOFs."""
        h = self.dt
        A = (1 - self.am) * self.M_lin + (1 - self.af) * (self.gamma * h * fi.C + self.beta * h * h * fi.K)
        if self.d == 6:
            Jw = np.einsum("nij,njk,nlk->nil", s.R, self.J_body, s.R)
            blk = self.rdofs.reshape(-1, 3)
            rows = np.repeat(blk, 3, axis=1).ravel()
            cols = np.tile(blk, (1, 3)).ravel()
            A = A + sp.csr_matrix(((1 - self.am) * Jw.ravel(), (rows, cols)), shape=A.shape)
        self._lu = spla.splu(A.tocsr()[self.free][:, self.free].tocsc())
        self.factorizations += 1

    # ---------------------------------------------------------------- public API
    def initial_state(self, x: np.ndarray | None = None, v: np.ndarray | None = None,
                      w: np.ndarray | None = None, t: float = 0.0,
                      grasps: GraspFn | None = None) -> ObjectState:
        """State at rest (or with given velocities) and the consistent initial acceleration."""
        obj = self.obj
        n = obj.n_nodes
        s = ObjectState(t, obj.nodes0.copy() if x is None else np.array(x, float),
                        np.zeros((n, 3)) if v is None else np.array(v, float), np.zeros((n, 3)))
        if self.d == 6:
            s.R = np.tile(np.eye(3), (n, 1, 1))
            s.w = np.zeros((n, 3)) if w is None else np.array(w, float)
            s.al = np.zeros((n, 3))
        if self.grasped:
            self._apply_grasps(s, grasps(t))
        g, _ = self._forces(s, self.f_gravity)
        # M a0 = −g with the grasped accelerations prescribed (rotary inertia at R = I is M's block)
        full = self._pack(s.a, s.al)
        rhs = -g - self.M @ full
        if self.d == 6:  # gyroscopic moments ω × J ω (J_w = J_body at R = I)
            rhs[self.rdofs] -= np.cross(s.w, np.einsum("nij,nj->ni", self.J_body, s.w)).ravel()
        full[self.free] += spla.splu(self.Mff).solve(rhs[self.free])
        s.a, s.al = self._unpack(full)
        s.g = g
        return s

    def step(self, s: ObjectState, grasps: GraspFn | None = None,
             f_ext: Callable[[float], np.ndarray] | None = None) -> tuple[ObjectState, StepInfo]:
        """Advance one step of ``dt``.

        Parameters
        ----------
        grasps : t -> {name: GraspMotion} for every grasp in ``grasped`` (evaluated at t + dt).
        f_ext : optional t -> (ndof,) extra external load (added to gravity) [N, N m].
        """
        h, am, af, gam, bet = self.dt, self.am, self.af, self.gamma, self.beta
        t1 = s.t + h
        fext1 = self.f_gravity + (f_ext(t1) if f_ext is not None else 0.0)
        # Newton start: a_{n+1} extrapolated from a_n and a_{n−1} (a_n on the first step); the
        # kinematic fields of ``new`` are rebuilt from it by _update_kinematics
        new = ObjectState(t1, s.x, s.v, s.a, s.R, s.w, s.al)
        a_vec = self._pack(s.a, s.al)
        a_now = a_vec.copy()
        if s.a_prev is not None:  # linear extrapolation of the acceleration: a better Newton start
            a_vec = 2.0 * a_vec - s.a_prev
        motions = grasps(t1) if self.grasped else {}
        refact = False
        it = 0
        g_old = s.g
        inertia_old = s.inertia if s.inertia is not None else self._inertia(s)
        scale = max(np.abs(fext1).max(), np.abs(inertia_old).max(), 1e-12)
        for it in range(1, self.max_iter + 1):
            self._update_kinematics(s, new, a_vec)
            if self.grasped:
                self._apply_grasps(new, motions)
                a_vec = self._pack(new.a, new.al)
            # refresh the factorization on first use, after a slow previous step, and every
            # ``reuse`` iterations of a step that does not converge on the current one
            refresh = self._lu is None or it % (self.reuse + 1) == 0 or (it == 1 and self._stale)
            g1, fi = self._forces(new, fext1, tangent=refresh)
            inertia_new = self._inertia(new)
            r = (1 - am) * inertia_new + am * inertia_old + (1 - af) * g1 + af * g_old
            rf = r[self.free]
            if np.abs(rf).max() <= max(self.tol * scale, self.force_floor):
                break
            if refresh:
                self._factorize(new, fi)
                refact = True
            a_vec[self.free] -= self._lu.solve(rf)
            new.a, new.al = self._unpack(a_vec)
        else:
            raise FloatingPointError(f"generalized-α Newton did not converge in {self.max_iter} iterations "
                                     f"at t={t1:.4f} s (residual {np.abs(rf).max():.3e})")
        new.g = g1
        new.inertia = inertia_new
        new.a_prev = a_now
        self._stale = it > self.reuse  # slow convergence: refresh the factorization next step
        info = StepInfo(it, refact)
        if self.grasped:
            # the residual on the grasped DOFs is what the grasps must exert on the object
            for name, idx in zip(self.grasped, self._grasp_dof_sets):
                f_nodes = r[idx].reshape(-1, self.d)
                pts = new.x[self.obj.grasp_nodes[name]]
                p = motions[name].p
                force = f_nodes[:, :3].sum(axis=0)
                moment = np.cross(pts - p, f_nodes[:, :3]).sum(axis=0)
                if self.d == 6:
                    moment += f_nodes[:, 3:].sum(axis=0)
                info.grasp_wrenches[name] = np.concatenate([force, moment])
        return new, info

    def _update_kinematics(self, s: ObjectState, new: ObjectState, a_vec: np.ndarray) -> None:
        """Newmark updates of positions/velocities (and rotations) from a_{n+1}."""
        h, gam, bet = self.dt, self.gamma, self.beta
        a1, al1 = self._unpack(a_vec)
        new.a = a1
        new.x = s.x + h * s.v + h * h * ((0.5 - bet) * s.a + bet * a1)
        new.v = s.v + h * ((1 - gam) * s.a + gam * a1)
        if self.d == 6:
            new.al = al1
            dth = h * s.w + h * h * ((0.5 - bet) * s.al + bet * al1)
            new.R = np.einsum("nij,njk->nik", rotation_exp(dth), s.R)
            new.w = s.w + h * ((1 - gam) * s.al + gam * al1)

    # ---------------------------------------------------------------- diagnostics
    def kinetic_energy(self, s: ObjectState) -> float:
        ke = 0.5 * s.v.ravel() @ (self.M[self.tdofs][:, self.tdofs] @ s.v.ravel())
        if self.d == 6:
            Jw = np.einsum("nij,njk,nlk->nil", s.R, self.J_body, s.R)
            ke += 0.5 * np.einsum("ni,nij,nj->", s.w, Jw, s.w)
        return float(ke)

    def momentum(self, s: ObjectState, about: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Linear [kg m/s] and angular momentum [kg m²/s] about ``about`` (default origin)."""
        Mt = self.M[self.tdofs][:, self.tdofs]
        pv = (Mt @ s.v.ravel()).reshape(-1, 3)  # nodal momenta (consistent mass: exact for linear fields)
        o = np.zeros(3) if about is None else about
        L = np.cross(s.x - o, pv).sum(axis=0)
        if self.d == 6:
            Jw = np.einsum("nij,njk,nlk->nil", s.R, self.J_body, s.R)
            L += np.einsum("nij,nj->i", Jw, s.w)
        return pv.sum(axis=0), L
