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

Implementation: the node loops (Newmark update, grasped nodes, inertia forces, residual, grasp wrenches, the
grasp frames' constant-acceleration motion) are the compiled kernels of ``mm_object_fem.kernels``; the element
group's forces and tangents come from its own kernel (``forces_into``) into its fixed CSR pattern
(``mm_object_fem.assembly.Pattern``), so the Newton matrix is a linear combination of pattern data arrays and
its free and grasp blocks are gathers with index maps computed once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from mm_dynamics.kernels import chordal_mean_rotation_kernel

from .grasp import grasp_dofs, grasp_transform
from .kernels import (apply_grasps_kernel, corotated_residual_kernel, frames_constant_acceleration_kernel,
                      ga_predict_kernel, ga_residual_kernel, grasp_resync_kernel, grasp_wrench_kernel,
                      inertia_kernel, newton_update_kernel)
from .so3 import rotation_exp
from .model import GRAVITY, FEObject

_NO_R = np.zeros((0, 3, 3))
_NO_V = np.zeros((0, 3))
_NO_LAMBDA = np.zeros((0, 6, 6))
_NO_S = np.zeros((0, 0))
_EYE3 = np.eye(3)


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


class _Frames:
    """Grasp-frame motions as arrays (m grasps): P, V, W, A, AL (m, 3), Rg (m, 3, 3); see :class:`GraspMotion`."""

    def __init__(self, m: int) -> None:
        self.P, self.V, self.W, self.A, self.AL = (np.zeros((m, 3)) for _ in range(5))
        self.Rg = np.zeros((m, 3, 3))

    @classmethod
    def of(cls, motions: dict[str, GraspMotion], names: tuple[str, ...]) -> "_Frames":
        f = cls(len(names))
        for k, n in enumerate(names):
            g = motions[n]
            f.P[k], f.Rg[k], f.V[k], f.W[k], f.A[k], f.AL[k] = g.p, g.Rg, g.v, g.w, g.a, g.al
        return f

    def motions(self, names: tuple[str, ...]) -> dict[str, GraspMotion]:
        """The motions as GraspMotion views of these arrays (do not modify the arrays afterwards)."""
        return {n: GraspMotion(self.P[k], self.Rg[k], self.V[k], self.W[k], self.A[k], self.AL[k])
                for k, n in enumerate(names)}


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
        n, nd = obj.n_nodes, obj.ndof
        self.grasped = tuple(grasped)
        fixed = np.concatenate([grasp_dofs(obj, g) for g in self.grasped]) if grasped else np.zeros(0, int)
        self.fixed = np.sort(fixed).astype(np.int64)
        self.free = np.setdiff1d(np.arange(nd), self.fixed).astype(np.int64)
        self._fixed_order = np.argsort(fixed, kind="stable")       # grasp-order DOFs → sorted ``fixed``
        self._fixed_slot = np.argsort(self._fixed_order).astype(np.int32)  # grasp-order DOF → its column in ``fixed``
        # grasped nodes, concatenated in grasp order: node, grasp index, reference offset from the grasp point
        nodes = [obj.grasp_nodes[g] for g in self.grasped]
        self._gnodes = np.concatenate(nodes).astype(np.int64) if nodes else np.zeros(0, np.int64)
        self._ggrasp = np.repeat(np.arange(len(nodes)), [a.size for a in nodes]).astype(np.int64)
        self._goffsets = np.concatenate([[0], np.cumsum([a.size for a in nodes])]).astype(np.int64)
        self._r0 = (obj.nodes0[self._gnodes] - np.array([obj.grasp_points[g] for g in self.grasped])[self._ggrasp]
                    if nodes else np.zeros((0, 3)))
        self.f_gravity = obj.gravity_force(gravity)
        self._gravity_scale = float(np.abs(self.f_gravity).max())
        self.M = obj.M.tocsr()
        self.rdofs = (np.arange(n)[:, None] * d + 3 + np.arange(3)[None, :]).ravel() if d == 6 else None
        # the group's pattern: M, K, C and the Newton matrix share it
        pat = obj.group.pattern
        self.pattern = pat
        rows = np.repeat(np.arange(nd), np.diff(pat.indptr))
        cols = pat.indices.astype(np.int64)
        self._M_data = pat.data_of(self.M, f"{obj.spec.name}: mass matrix")
        if d == 6:   # translational block only; rotations use the current J_w
            rot = (np.arange(nd) % 6) >= 3
            self._M_lin = np.where(rot[rows] | rot[cols], 0.0, self._M_data)
            blk = self.rdofs.reshape(-1, 3)
            self._jw_pos = pat.positions(np.repeat(blk, 3, axis=1).ravel(), np.tile(blk, (1, 3)).ravel())
        else:
            self._M_lin = self._M_data
        # the translational mass is m_node ⊗ I₃ (rigid-motion invariant elements): the inertia kernel uses m_node
        m_node = self.M[::d][:, ::d].tocsr()
        m_node.sort_indices()
        M_lin = pat.csr(self._M_lin)
        if abs(M_lin - sp.kron(m_node, sp.diags([1.0, 1.0, 1.0] + [0.0] * (d - 3)), format="csr")).max() > \
                1e-12 * abs(m_node).max():
            raise ValueError(f"{obj.spec.name}: the translational mass matrix is not m ⊗ I3")
        self._m_node_csr = m_node
        self._m_node = (m_node.indptr.astype(np.int32), m_node.indices.astype(np.int32), m_node.data)
        tperm = pat.positions(cols, rows)                          # data position of the transposed entry
        ptr, ind, src = pat.submatrix(self.free, self.free)
        self._ff = (ptr, ind, tperm[src])                          # CSC of A_ff = CSR of A_ffᵀ (symmetric pattern)
        self._sub = {key: pat.submatrix(r, c) + (c.size,) for key, (r, c) in
                     {"fG": (self.free, self.fixed), "GG": (self.fixed, self.fixed), "Gf": (self.fixed, self.free),
                      "aG": (np.arange(nd), self.fixed)}.items()}
        self._Mff = spla.splu(self._csc_ff(self._M_data))
        self.J_body = np.ascontiguousarray(obj.group.rotary_inertia_body()) if d == 6 else _NO_R
        self.mat = obj.spec.material
        self._K = np.empty(pat.nnz)
        self._C = np.empty(pat.nnz)
        self._lu = None
        self._stale = False
        self._A = None
        self._A_att = None
        self._schur = None
        self._KC_fixed = None
        self.factorizations = 0
        # round-off floor of the residual: forces come from positions, so |δf| ~ ε K |x|
        extent = max(float(np.abs(obj.nodes0).max()), 1.0)
        self.force_floor = 256 * np.finfo(float).eps * float(np.abs(obj.group.stiffness_matrix().diagonal()).max()) * extent

    # ---------------------------------------------------------------- helpers
    def _csc_ff(self, data: np.ndarray) -> sp.csc_matrix:
        ptr, ind, src = self._ff
        return sp.csc_matrix((data[src], ind, ptr), shape=(self.free.size, self.free.size))

    def _block(self, key: str, data: np.ndarray) -> sp.csr_matrix:
        ptr, ind, src, ncol = self._sub[key]
        return sp.csr_matrix((data[src], ind, ptr), shape=(ptr.size - 1, ncol))

    def _pack(self, lin: np.ndarray, ang: np.ndarray | None) -> np.ndarray:
        """(ndof,) node-major packing of (N,3) translational and (for 6-DOF nodes) rotational fields."""
        if self.d == 3:
            return np.array(lin, float).ravel()
        return np.concatenate([lin, ang], axis=1).ravel()

    def _unpack(self, vec: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        v = vec.reshape(-1, self.d)
        return (v[:, :3].copy(), v[:, 3:].copy()) if self.d == 6 else (v.copy(), None)

    def _rot(self, s: ObjectState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (s.R, s.w, s.al) if self.d == 6 else (_NO_R, _NO_V, _NO_V)

    def _forces(self, s: ObjectState, f_ext: np.ndarray, tangent: bool = False):
        fi = self.obj.group.internal_forces(s.x, s.v, s.R, s.w, alpha=self.mat.alpha, beta=self.mat.beta,
                                            tangent=tangent)
        return fi.f_elastic + fi.f_damping - f_ext, fi

    def _inertia(self, s: ObjectState, a_vec: np.ndarray | None = None) -> np.ndarray:
        """M a (+ J_w α + ω × J_w ω on rotational DOFs) (``kernels.inertia_kernel``)."""
        out = np.empty(self.obj.ndof)
        R, w, al = self._rot(s)
        inertia_kernel(*self._m_node, self._pack(s.a, s.al) if a_vec is None else a_vec, R, self.J_body, w, al, out)
        return out

    def _apply_grasps(self, s: ObjectState, f: _Frames, a_vec: np.ndarray) -> None:
        """Set positions/velocities/accelerations (and orientations) of grasped nodes from their frames, and their
        entries of the packed accelerations a_vec (``kernels.apply_grasps_kernel``)."""
        R, w, al = self._rot(s)
        apply_grasps_kernel(self._gnodes, self._ggrasp, self._r0, f.P, f.Rg, f.V, f.W, f.A, f.AL,
                            s.x, R, s.v, w, s.a, al, a_vec)

    def _wrenches(self, s: ObjectState, r: np.ndarray, f: _Frames) -> np.ndarray:
        """(m, 6) wrench [force; moment about the grasp point] of the residual r on each grasp's nodes."""
        m = len(self.grasped)
        out, rg = np.empty((m, 6)), np.empty((m, 6))
        grasp_wrench_kernel(r, s.x, self._gnodes, self._goffsets, f.P, _NO_LAMBDA, out, out, out, rg)
        return out

    def _factorize(self, s: ObjectState, K: np.ndarray, C: np.ndarray, f: _Frames) -> None:
        """LU of the Newton matrix (1−α_m)M(+J_w) + (1−α_f)(γhC + βh²K) on the free DOFs (pattern data K, C) at
        state s with grasp frames f (where :meth:`grasp_schur` builds the Schur complement, on first use).  The grasp
        frames' orientations are kept: later solves use the factorization co-rotated with the object
        (:meth:`_co_rotation`)."""
        h = self.dt
        A = (1 - self.am) * self._M_lin + (1 - self.af) * (self.gamma * h * C + self.beta * h * h * K)
        # columns of the grasped DOFs for attached grasps, which move with constant acceleration over the
        # step (x₁ = x₀ + h v₀ + ½h² ā, v₁ = v₀ + h ā): ∂r/∂ā = (1−α_m)M + (1−α_f)(hC + ½h²K)
        A_att = (1 - self.am) * self._M_lin + (1 - self.af) * (h * C + 0.5 * h * h * K)
        if self.d == 6:
            Jw = np.einsum("nij,njk,nlk->nil", s.R, self.J_body, s.R)
            A[self._jw_pos] += (1 - self.am) * Jw.ravel()
            A_att[self._jw_pos] += (1 - self.am) * Jw.ravel()
        self._lu = spla.splu(self._csc_ff(A))
        self._A, self._A_att = A, A_att
        # tangents restricted to the grasped columns, for the linear update of a resynchronized state
        self._KC_fixed = (self._block("aG", K), self._block("aG", C))
        for B in self._KC_fixed:
            B.indptr, B.indices = B.indptr.astype(np.int32), B.indices.astype(np.int32)
        self._Rg_fact = f.Rg.copy()
        self._fact_state = (s.x.copy(), f.P.copy())   # the Schur complement is built there, on first use
        self._schur = None
        self.factorizations += 1

    def _grasp_map(self, x: np.ndarray, P: np.ndarray) -> np.ndarray:
        """T (n_fixed, 6m): grasped-node DOF increments per grasp-frame increment [δp; δθ] for node positions x
        and grasp points P (m, 3)."""
        m = len(self.grasped)
        T = np.zeros((self.fixed.size, 6 * m))
        o = 0
        for k, name in enumerate(self.grasped):
            Tk = grasp_transform(self.obj, name, x, P[k])
            T[o:o + Tk.shape[0], 6 * k:6 * k + 6] = Tk
            o += Tk.shape[0]
        return T[self._fixed_order]

    def grasp_schur(self, s: ObjectState) -> tuple[np.ndarray, np.ndarray]:
        """(S_obj (6m,6m), X (n_free,6m)): the object's dynamic stiffness at the grasp coordinates for grasp
        frames moving with constant acceleration over the step, S_obj = Tᵀ(A'_GG − A_Gf A_ff⁻¹ A'_fG)T
        (A' = the grasp columns of the Newton matrix for that motion), and X = A_ff⁻¹ A'_fG T — of the current
        factorization, co-rotated to the orientation of the grasp frames of s (world axes)."""
        f = _Frames.of(s.frames, self.grasped)
        if self._A is None:
            _, fi = self._forces(s, self.f_gravity, tangent=True)
            self._factorize(s, fi.K.data, fi.C.data, f)
        Q = self._co_rotation(f.Rg)
        m = len(self.grasped)
        Q6, Qn = np.kron(np.eye(2 * m), Q), np.kron(np.eye(self.free.size // 3), Q)
        S, X = self._grasp_schur_f()[:2]
        return Q6 @ S @ Q6.T, Qn @ X @ Q6.T

    def _co_rotation(self, Rg: np.ndarray) -> np.ndarray:
        """Q (3, 3): the object's rotation since the factorization, the chordal mean of the grasp frames' rotations
        R_g R_g,factᵀ (identity without grasps).  A rigid rotation Q turns the Newton matrix into Q̃ A_f Q̃ᵀ
        (M ⊗ I₃ and co-rotational K, C, J_w are covariant), so solving with the rotated factorization keeps
        Newton's convergence through large turns without refactorizing."""
        if not self.grasped:
            return _EYE3
        return chordal_mean_rotation_kernel(Rg, self._Rg_fact)

    def _grasp_schur_f(self) -> tuple[np.ndarray, ...]:
        """(S_obj, X, T, T3 = (A_Gf T)ᵀ) of the current factorization, in its frame (at the state it was taken)."""
        if self._schur is None:
            self._schur = self._build_schur(*self._fact_state)
        return self._schur

    def _build_schur(self, x: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, ...]:
        """(S_obj, X, T, T3 = (A_Gf T)ᵀ) of the current factorization at node positions x, grasp points P."""
        T = self._grasp_map(x, P)
        X = np.ascontiguousarray(self._lu.solve(np.asarray(self._block("fG", self._A_att) @ T)))
        AGf = self._block("Gf", self._A)
        S = np.ascontiguousarray(T.T @ (self._block("GG", self._A_att) @ T) - T.T @ np.asarray(AGf @ X))
        return S, X, T, np.ascontiguousarray((AGf.T @ T).T)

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
        full = self._pack(s.a, s.al)
        if self.grasped:
            self._apply_grasps(s, _Frames.of(grasps(t), self.grasped), full)
        g, _ = self._forces(s, self.f_gravity)
        # M a0 = −g with the grasped accelerations prescribed (rotary inertia at R = I is M's block)
        rhs = -g - self.M @ full
        if self.d == 6:  # gyroscopic moments ω × J ω (J_w = J_body at R = I)
            rhs[self.rdofs] -= np.cross(s.w, np.einsum("nij,nj->ni", self.J_body, s.w)).ravel()
        full[self.free] += self._Mff.solve(rhs[self.free])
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
        h, am, af, d = self.dt, self.am, self.af, self.d
        t1 = s.t + h
        fext1 = self.f_gravity + f_ext(t1) if f_ext is not None else self.f_gravity
        n, nd, m = self.obj.n_nodes, self.obj.ndof, len(self.grasped)
        new = ObjectState(t1, np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)))
        if d == 6:
            new.R, new.w, new.al = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3))
        R0, w0, al0 = self._rot(s)
        R1, w1, al1 = self._rot(new)
        # Newton start: a_{n+1} extrapolated from a_n and a_{n−1} (a_n on the first step)
        a_now = self._pack(s.a, s.al)
        a_vec = 2.0 * a_now - s.a_prev if s.a_prev is not None else a_now.copy()
        names = self.grasped
        if attached is not None:
            if s.frames is None:
                raise ValueError("attached grasps need the grasp frames in the state (ObjectState.frames)")
            f0 = _Frames.of(s.frames, names)
            a_g = np.concatenate([f0.A, f0.AL], axis=1)
            Lam = np.array([attached[g].Lambda for g in names], float).reshape(m, 6, 6)
            force = np.array([attached[g].force for g in names], float).reshape(m, 6)
            f = _Frames(m)
            frames_constant_acceleration_kernel(f0.P, f0.Rg, f0.V, f0.W, a_g, h, f.P, f.Rg, f.V, f.W, f.A, f.AL)
        else:
            f = _Frames.of(grasps(t1), names) if m else _Frames(0)
            f0 = f
            Lam = _NO_LAMBDA
            a_g = force = np.zeros((m, 6))
        f0_args = (f0.P, f0.Rg, f0.V, f0.W, h, f.P, f.Rg, f.V, f.W, f.A, f.AL)
        refact = False
        g_old = s.g
        inertia_old = s.inertia if s.inertia is not None else self._inertia(s)
        scale = max(np.abs(fext1).max() if f_ext is not None else self._gravity_scale, np.abs(inertia_old).max(),
                    1e-12)
        if attached is not None:
            scale = max(scale, np.abs(force).max())
        tol = max(self.tol * scale, self.force_floor)
        group, mat, free = self.obj.group, self.mat, self.free
        f_el, f_d, g1, r, inertia_new = (np.empty(nd) for _ in range(5))
        work = np.empty(free.size)
        wrenches, rg = np.zeros((m, 6)), np.zeros((m, 6))
        empty = np.empty(0)
        Q = None          # the object's rotation since the factorization: once per step and factorization
        for it in range(1, self.max_iter + 1):
            ga_predict_kernel(s.x, R0, s.v, s.a, w0, al0, a_vec, h, self.gamma, self.beta, new.x, R1, new.v, new.a,
                              w1, al1, self._gnodes, self._ggrasp, self._r0, f.P, f.Rg, f.V, f.W, f.A, f.AL)
            # refresh the factorization on first use, after a slow previous step, and every
            # ``reuse`` iterations of a step that does not converge on the current one
            refresh = self._lu is None or it % (self.reuse + 1) == 0 or (it == 1 and self._stale)
            group.forces_into(new.x, R1, new.v, w1, mat.alpha, mat.beta, refresh, f_el, f_d,
                              self._K if refresh else empty, self._C if refresh else empty)
            res = ga_residual_kernel(*self._m_node, a_vec, R1, self.J_body, w1, al1, inertia_new, inertia_old, f_el,
                                     f_d, fext1, g_old, am, af, free, g1, r, new.x, self._gnodes, self._goffsets,
                                     f.P, Lam, a_g, force, wrenches, rg)
            if res <= tol:
                break
            if not np.isfinite(res):
                raise FloatingPointError(f"generalized-α diverged at t={t1:.4f} s (non-finite residual)")
            if refresh:
                self._factorize(new, self._K, self._C, f)
                refact, Q = True, None
            if Q is None:
                Q = self._co_rotation(f.Rg)
            corotated_residual_kernel(r, free, Q, work)
            y = self._lu.solve(work)
            if attached is None:
                newton_update_kernel(y, free, Q, _NO_S, _NO_LAMBDA, _NO_S, _NO_S, rg, a_vec, a_g, *f0_args)
            else:
                S_obj, X, _, T3 = self._grasp_schur_f()
                newton_update_kernel(y, free, Q, S_obj, Lam, T3, X, rg, a_vec, a_g, *f0_args)
        else:
            raise FloatingPointError(f"generalized-α Newton did not converge in {self.max_iter} iterations "
                                     f"at t={t1:.4f} s (residual {res:.3e})")
        if m:
            new.frames = f.motions(names)
        new.g = g1
        new.inertia = inertia_new
        new.a_prev = a_now
        self._stale = it > self.reuse  # slow convergence: refresh the factorization next step
        info = StepInfo(it, refact)
        for k, name in enumerate(names):
            info.grasp_wrenches[name] = wrenches[k]
        return new, info

    def resync_grasps(self, s: ObjectState, frames: dict[str, GraspMotion]) -> ObjectState:
        """State ``s`` with the grasp frames (and their nodes) moved to ``frames`` (pose and twist; the
        accelerations are kept): the co-simulation's object side re-aligns with the reported end-effector
        motion each macro step.  The residual forces of the new state are re-evaluated."""
        six = self.d == 6
        new = ObjectState(s.t, s.x.copy(), s.v.copy(), s.a.copy(), s.R.copy() if six else None,
                          s.w.copy() if six else None, s.al.copy() if six else None, a_prev=s.a_prev)
        new.frames = {n: GraspMotion(frames[n].p, frames[n].Rg, frames[n].v, frames[n].w,
                                     s.frames[n].a, s.frames[n].al) for n in self.grasped}
        a_vec = self._pack(new.a, new.al)
        fr = _Frames.of(new.frames, self.grasped)
        self._apply_grasps(new, fr, a_vec)
        if self._KC_fixed is None or s.g is None:
            new.g, _ = self._forces(new, self.f_gravity)
        else:
            # the grasped nodes moved by δ (≈ the co-simulation's prediction error, far below the
            # deformation scale): first-order update g + K δu + C δv with the last tangents, exact to O(δ²)
            K, C = self._KC_fixed
            R0, w0, _ = self._rot(s)
            R1, w1, _ = self._rot(new)
            new.g = np.empty(self.obj.ndof)
            grasp_resync_kernel(s.x, R0, s.v, w0, new.x, R1, new.v, w1, self._gnodes, self._fixed_slot,
                                K.indptr, K.indices, K.data, C.indptr, C.indices, C.data, self._co_rotation(fr.Rg),
                                s.g, new.g)
        new.inertia = self._inertia(new, a_vec)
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
        fr = _Frames.of(rest, self.grasped)
        self._apply_grasps(s, fr, self._pack(s.a, s.al))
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
        W = self._wrenches(s, g, fr)
        return s, {name: W[k].copy() for k, name in enumerate(self.grasped)}

    # ---------------------------------------------------------------- diagnostics
    def kinetic_energy(self, s: ObjectState) -> float:
        ke = 0.5 * float(np.sum(s.v * (self._m_node_csr @ s.v)))
        if self.d == 6:
            Jw = np.einsum("nij,njk,nlk->nil", s.R, self.J_body, s.R)
            ke += 0.5 * np.einsum("ni,nij,nj->", s.w, Jw, s.w)
        return float(ke)

    def momentum(self, s: ObjectState, about: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Linear [kg m/s] and angular momentum [kg m²/s] about ``about`` (default origin)."""
        pv = self._m_node_csr @ s.v  # nodal momenta (consistent mass: exact for linear fields)
        o = np.zeros(3) if about is None else about
        L = np.cross(s.x - o, pv).sum(axis=0)
        if self.d == 6:
            Jw = np.einsum("nij,njk,nlk->nil", s.R, self.J_body, s.R)
            L += np.einsum("nij,nj->i", Jw, s.w)
        return pv.sum(axis=0), L
