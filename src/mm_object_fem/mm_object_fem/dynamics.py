"""Implicit time integration of the object: generalized-α (Chung & Hulbert 1993) with Newton iterations.

Equation of motion (Tanner 2001 eq. 22 with co-rotational internal forces):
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

Attached grasps (``step(..., attached=…)``, the object side of the co-simulation): instead of being
prescribed, each grasp frame is a body with the robot's operational-space inertia Λ_k and force
F_k − μ_k − ν_k (held over the step).  It moves with a constant acceleration ā_k over the step — exactly
how the robot integrates under a load held over the step, so the object's grasp frames and the
robots' end effectors stay together — and its equation Λ_k ā_k − (F_k − μ_k − ν_k) + G_k = 0 (G_k the
α-weighted grasp wrench on the object) joins the object's residual — the augmented object of Tanner 2001 eq. (23) with the
full FE object in place of its condensed M0, C0, K0.  Newton eliminates the grasp unknowns by a Schur
complement on the (6m) grasp coordinates: S = Tᵀ A'_GG T + Λ − Tᵀ A_Gf A_ff⁻¹ A'_fG T, with A the
Newton matrix, A' its grasp columns for the constant-acceleration motion and T the rigid grasp maps.

Factorization reuse: the Newton matrix (1−α_m)M + (1−α_f)(γhC + βh²K) is factorized once and
reused while Newton converges within ``reuse_iterations``; otherwise it is rebuilt from the
current tangent (a deterministic rule: same inputs, same sequence of factorizations).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
import pinocchio as pin
import scipy.sparse as sp
from scipy.linalg import block_diag
import scipy.sparse.linalg as spla

from mm_dynamics.geometry import cross_rows, skew

from .grasp import grasp_dofs
from .model import GRAVITY, FEObject


def _rotvec(R: np.ndarray) -> np.ndarray:
    """Small-angle rotation vectors (N,3) of rotations R (N,3,3): vee of the skew part (exact to O(θ³))."""
    return 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)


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
    frames: dict[str, GraspMotion] | None = None  # motion of each grasped frame at this state


@dataclass(frozen=True)
class GraspImpedance:
    """What a robot holding a grasp contributes to the step (its operational-space model, eq. 21).

    The grasp frame is the robot's end effector with Λ a + μ + ν = F + W (W: wrench of the object on
    the end effector, world axes, at the grasp point).  ``Lambda`` (6,6) [kg, kg m²] and
    ``force`` = F − μ − ν (6,) [N, N m] are held over the step.
    """

    Lambda: np.ndarray
    force: np.ndarray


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
        self._A = None
        self._schur = None
        self._KC_fixed = None
        self.factorizations = 0
        n = obj.n_nodes
        self.tdofs = obj.translation_dofs().ravel()
        self.rdofs = (np.arange(n)[:, None] * d + 3 + np.arange(3)[None, :]).ravel() if d == 6 else None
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
        mom = np.einsum("nij,nj->ni", Jw, s.al) + cross_rows(s.w, np.einsum("nij,nj->ni", Jw, s.w))
        out[self.rdofs] = mom.ravel()
        return out

    def _apply_grasps(self, s: ObjectState, motions: dict[str, GraspMotion]) -> None:
        """Set positions/velocities/accelerations (and orientations) of grasped nodes from their frames."""
        for name in self.grasped:
            gm = motions[name]
            P0 = self.obj.grasp_points[name]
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
        # columns of the grasped DOFs for attached grasps, which move with constant acceleration over the
        # step (x₁ = x₀ + h v₀ + ½h² ā, v₁ = v₀ + h ā): ∂r/∂ā = (1−α_m)M + (1−α_f)(hC + ½h²K)
        A_att = (1 - self.am) * self.M_lin + (1 - self.af) * (h * fi.C + 0.5 * h * h * fi.K)
        if self.d == 6:
            Jw = np.einsum("nij,njk,nlk->nil", s.R, self.J_body, s.R)
            blk = self.rdofs.reshape(-1, 3)
            rows = np.repeat(blk, 3, axis=1).ravel()
            cols = np.tile(blk, (1, 3)).ravel()
            Jw_mat = sp.csr_matrix(((1 - self.am) * Jw.ravel(), (rows, cols)), shape=A.shape)
            A = A + Jw_mat
            A_att = A_att + Jw_mat
        A = A.tocsr()
        self._lu = spla.splu(A[self.free][:, self.free].tocsc())
        self._A = A
        self._A_att = A_att.tocsc()[:, self.fixed].tocsr()
        # tangents restricted to the grasped columns, for the linear update of a resynchronized state
        self._KC_fixed = (fi.K.tocsc()[:, self.fixed].tocsr(), fi.C.tocsc()[:, self.fixed].tocsr())
        self._schur = None  # grasp Schur complement, rebuilt on demand for the new factorization
        self.factorizations += 1

    def _grasp_map(self, s: ObjectState) -> np.ndarray:
        """T (n_fixed, 6m): grasped-node DOF increments per grasp-frame increment [δp; δθ], current geometry."""
        d = self.d
        T = np.zeros((self.fixed.size, 6 * len(self.grasped)))
        pos = {dof: i for i, dof in enumerate(self.fixed)}
        for k, (name, dofs) in enumerate(zip(self.grasped, self._grasp_dof_sets)):
            nodes = self.obj.grasp_nodes[name]
            r = s.x[nodes] - s.frames[name].p
            for j in range(nodes.size):
                row = pos[dofs[j * d]]
                T[row:row + 3, 6 * k:6 * k + 3] = np.eye(3)
                T[row:row + 3, 6 * k + 3:6 * k + 6] = -skew(r[j])
                if d == 6:
                    T[row + 3:row + 6, 6 * k + 3:6 * k + 6] = np.eye(3)
        return T

    def grasp_schur(self, s: ObjectState) -> tuple[np.ndarray, np.ndarray]:
        """(S_obj (6m,6m), X (n_free,6m)): the object's dynamic stiffness at the grasp coordinates for grasp
        frames moving with constant acceleration over the step, S_obj = Tᵀ(A'_GG − A_Gf A_ff⁻¹ A'_fG)T
        (A' = the grasp columns of the Newton matrix for that motion), and X = A_ff⁻¹ A'_fG T."""
        if self._A is None:
            _, fi = self._forces(s, self.f_gravity, tangent=True)
            self._factorize(s, fi)
        if self._schur is None:
            T = self._grasp_map(s)
            A = self._A
            AfG = self._A_att[self.free]
            X = self._lu.solve(np.asarray((AfG @ T)))
            AGG = self._A_att[self.fixed]
            AGf = A[self.fixed][:, self.free]
            S = T.T @ (AGG @ T) - T.T @ np.asarray(AGf @ X)
            self._schur = (S, X, T, T.T @ AGf)
        return self._schur[0], self._schur[1]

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
             f_ext: Callable[[float], np.ndarray] | None = None,
             attached: dict[str, GraspImpedance] | None = None) -> tuple[ObjectState, StepInfo]:
        """Advance one step of ``dt``.

        Parameters
        ----------
        grasps : t -> {name: GraspMotion} for every grasp in ``grasped`` (evaluated at t + dt): prescribed
            grasp motion.
        f_ext : optional t -> (ndof,) extra external load (added to gravity) [N, N m].
        attached : instead of ``grasps``, {name: GraspImpedance} for every grasp in ``grasped``: the grasp
            frames move with the robots' operational-space models (module docstring); needs ``s.frames``.

        ``info.grasp_wrenches`` holds, per grasp, the α-weighted wrench the grasp exerts on the object
        [force; moment about the grasp point] (world axes) — minus the load the robot feels over the step.
        """
        h, am, af = self.dt, self.am, self.af
        t1 = s.t + h
        fext1 = self.f_gravity + (f_ext(t1) if f_ext is not None else 0.0)
        # Newton start: a_{n+1} extrapolated from a_n and a_{n−1} (a_n on the first step); the
        # kinematic fields of ``new`` are rebuilt from it by _update_kinematics
        new = ObjectState(t1, s.x, s.v, s.a, s.R, s.w, s.al)
        a_vec = self._pack(s.a, s.al)
        a_now = a_vec.copy()
        if s.a_prev is not None:  # linear extrapolation of the acceleration: a better Newton start
            a_vec = 2.0 * a_vec - s.a_prev
        m = len(self.grasped)
        if attached is not None:
            if s.frames is None:
                raise ValueError("attached grasps need the grasp frames in the state (ObjectState.frames)")
            a_g = np.array([np.concatenate([s.frames[n].a, s.frames[n].al]) for n in self.grasped])
            Lam = [np.asarray(attached[n].Lambda, float) for n in self.grasped]
            force = np.array([attached[n].force for n in self.grasped], float)
            motions = self._frames_constant_acceleration(s.frames, a_g)
        else:
            motions = grasps(t1) if self.grasped else {}
        refact = False
        it = 0
        g_old = s.g
        inertia_old = s.inertia if s.inertia is not None else self._inertia(s)
        scale = max(np.abs(fext1).max(), np.abs(inertia_old).max(), 1e-12)
        if attached is not None:
            scale = max(scale, np.abs(force).max())
        wrenches = np.zeros((m, 6))
        for it in range(1, self.max_iter + 1):
            self._update_kinematics(s, new, a_vec)
            if self.grasped:
                self._apply_grasps(new, motions)
                new.frames = motions
                a_vec = self._pack(new.a, new.al)
            # refresh the factorization on first use, after a slow previous step, and every
            # ``reuse`` iterations of a step that does not converge on the current one
            refresh = self._lu is None or it % (self.reuse + 1) == 0 or (it == 1 and self._stale)
            g1, fi = self._forces(new, fext1, tangent=refresh)
            inertia_new = self._inertia(new)
            r = (1 - am) * inertia_new + am * inertia_old + (1 - af) * g1 + af * g_old
            rf = r[self.free]
            for k in range(m):
                wrenches[k] = self._grasp_wrench(new, r, k, motions[self.grasped[k]].p)
            res = np.abs(rf).max() if rf.size else 0.0
            if attached is not None:
                rg = np.array([Lam[k] @ a_g[k] - force[k] + wrenches[k] for k in range(m)])
                res = max(res, np.abs(rg).max())
            if res <= max(self.tol * scale, self.force_floor):
                break
            if not np.isfinite(res):
                raise FloatingPointError(f"generalized-α diverged at t={t1:.4f} s (non-finite residual)")
            if refresh:
                self._factorize(new, fi)
                refact = True
            if attached is None:
                a_vec[self.free] -= self._lu.solve(rf)
            else:
                S_obj, X = self.grasp_schur(new)
                TtAGf = self._schur[3]
                S = S_obj + block_diag(*Lam)
                y = self._lu.solve(rf)
                d_g = np.linalg.solve(S, rg.ravel() - TtAGf @ y)
                a_vec[self.free] -= y - X @ d_g
                a_g = a_g - d_g.reshape(m, 6)
                motions = self._frames_constant_acceleration(s.frames, a_g)
            new.a, new.al = self._unpack(a_vec)
        else:
            raise FloatingPointError(f"generalized-α Newton did not converge in {self.max_iter} iterations "
                                     f"at t={t1:.4f} s (residual {res:.3e})")
        new.g = g1
        new.inertia = inertia_new
        new.a_prev = a_now
        self._stale = it > self.reuse  # slow convergence: refresh the factorization next step
        info = StepInfo(it, refact)
        for k, name in enumerate(self.grasped):
            info.grasp_wrenches[name] = wrenches[k].copy()
        return new, info

    def _grasp_wrench(self, s: ObjectState, r: np.ndarray, k: int, p: np.ndarray) -> np.ndarray:
        """Wrench [force; moment about p] of the residual on grasp k's nodes: what the grasp exerts."""
        f_nodes = r[self._grasp_dof_sets[k]].reshape(-1, self.d)
        pts = s.x[self.obj.grasp_nodes[self.grasped[k]]]
        force = f_nodes[:, :3].sum(axis=0)
        moment = cross_rows(pts - p, f_nodes[:, :3]).sum(axis=0)
        if self.d == 6:
            moment += f_nodes[:, 3:].sum(axis=0)
        return np.concatenate([force, moment])

    def _frames_constant_acceleration(self, frames: dict[str, GraspMotion], a_g: np.ndarray
                                      ) -> dict[str, GraspMotion]:
        """Grasp-frame motions at t_{n+1} for a constant acceleration a_g (m, 6) over the step — how the
        robot integrates under a load held over the step: p₁ = p₀ + h v₀ + ½h² a, v₁ = v₀ + h a,
        R₁ = exp([h ω₀ + ½h² α]×) R₀, ω₁ = ω₀ + h α."""
        h = self.dt
        out = {}
        for k, name in enumerate(self.grasped):
            f = frames[name]
            a, al = a_g[k, :3].copy(), a_g[k, 3:].copy()
            out[name] = GraspMotion(f.p + h * f.v + 0.5 * h * h * a, pin.exp3(h * f.w + 0.5 * h * h * al) @ f.Rg,
                                    f.v + h * a, f.w + h * al, a, al)
        return out

    def resync_grasps(self, s: ObjectState, frames: dict[str, GraspMotion]) -> ObjectState:
        """State ``s`` with the grasp frames (and their nodes) moved to ``frames`` (pose and twist; the
        accelerations are kept): the co-simulation's object side re-aligns with the reported end-effector
        motion each macro step.  The residual forces of the new state are re-evaluated."""
        new = replace(s, x=s.x.copy(), v=s.v.copy(), a=s.a.copy(),
                      R=None if s.R is None else s.R.copy(), w=None if s.w is None else s.w.copy(),
                      al=None if s.al is None else s.al.copy())
        new.frames = {n: GraspMotion(frames[n].p, frames[n].Rg, frames[n].v, frames[n].w,
                                     s.frames[n].a, s.frames[n].al) for n in self.grasped}
        self._apply_grasps(new, new.frames)
        if self._KC_fixed is None or s.g is None:
            new.g, _ = self._forces(new, self.f_gravity)
        else:
            # the grasped nodes moved by δ (≈ the co-simulation's prediction error, far below the
            # deformation scale): first-order update g + K δu + C δv with the last tangents, exact to O(δ²)
            du = self._pack(new.x - s.x, None if self.d == 3 else _rotvec(np.einsum("nij,nkj->nik", new.R, s.R)))
            dv = self._pack(new.v - s.v, None if self.d == 3 else new.w - s.w)
            K, C = self._KC_fixed
            new.g = s.g + K @ du[self.fixed] + C @ dv[self.fixed]
        new.inertia = self._inertia(new)
        return new

    def static_state(self, frames: dict[str, GraspMotion], t: float = 0.0, tol: float = 1e-10,
                     max_iter: int = 50) -> tuple[ObjectState, dict[str, np.ndarray]]:
        """Static equilibrium f_el(x) = f_gravity with the grasps held at ``frames`` (at rest): Newton on
        the free DOFs with the consistent tangent.  Returns the state at rest (zero accelerations) and the
        wrench each grasp exerts on the object [force; moment about the grasp point] (world axes)."""
        obj = self.obj
        n = obj.n_nodes
        s = ObjectState(t, obj.nodes0.copy(), np.zeros((n, 3)), np.zeros((n, 3)))
        if self.d == 6:
            s.R = np.tile(np.eye(3), (n, 1, 1))
            s.w = np.zeros((n, 3))
            s.al = np.zeros((n, 3))
        rest = {k: GraspMotion(f.p, f.Rg, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
                for k, f in frames.items()}
        self._apply_grasps(s, rest)
        s.frames = rest
        scale = max(np.abs(self.f_gravity).max(), 1e-12)
        for _ in range(max_iter):
            g, fi = self._forces(s, self.f_gravity, tangent=True)
            if np.abs(g[self.free]).max() <= max(tol * scale, self.force_floor):
                break
            K = fi.K.tocsr()[self.free][:, self.free].tocsc()
            du = np.zeros(obj.ndof)
            du[self.free] = -spla.spsolve(K, g[self.free])
            lin, ang = self._unpack(du)
            s.x = s.x + lin
            if self.d == 6:
                s.R = np.einsum("nij,njk->nik", rotation_exp(ang), s.R)
        else:
            raise FloatingPointError(f"static equilibrium of {obj.spec.name!r} not found in {max_iter} Newton "
                                     f"iterations (residual {np.abs(g[self.free]).max():.3e} N)")
        s.g = g
        s.inertia = np.zeros(obj.ndof)
        return s, {name: self._grasp_wrench(s, g, k, rest[name].p) for k, name in enumerate(self.grasped)}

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
