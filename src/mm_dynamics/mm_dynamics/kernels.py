"""Compiled kernels of the robot hot paths (numba, ``cache=True``, no fastmath: IEEE arithmetic in source order,
so identical inputs give identical bits in every process).

One implementation per kernel; the Python callers (``nonholonomic.py``, ``dynamics.py``, the stability margins)
pack the model's constants into flat arrays once (``nonholonomic.StateLayout``) and pass preallocated outputs.

The compiled code lives in ``NUMBA_CACHE_DIR``: ``<venv>/var/numba-cache`` when running inside a virtual
environment (set here before numba is imported, unless the caller set it), so every process of the node graph
loads the same machine code and none compiles; ``make venv`` warms the cache (``python -m mm_dynamics.kernels``,
``python -m mm_controller.kernels``).
Signatures are explicit, so importing this module loads (or compiles) every kernel at once.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

if sys.prefix != sys.base_prefix:   # inside a venv: one cache for every process of this install
    os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(sys.prefix) / "var" / "numba-cache"))

import math  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402

if os.environ.get("NUMBA_CACHE_DIR") and numba.config.CACHE_DIR != os.environ["NUMBA_CACHE_DIR"]:
    numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]   # numba was imported first: it read no value

# layout of the integer ``dims`` array of :func:`constrained_state_kernel`
NV, N_ETA, N_SEED, N_MOB, ETA_GROUP0, ETA_ARM0, SEED_ARM0, ARM_V0, N_ARM, N_GROUPS = range(10)
# columns of the per-wheel float table ``wf`` (fixed and steered wheels)
WF_LX, WF_LY, WF_INV_R, WF_HEADING, WF_COUPLING, WF_ACK_LENGTH = range(6)
# columns of the per-wheel integer table ``wi``
WI_SPIN_V, WI_SPIN_SEED, WI_GROUP, WI_STEER_V, WI_STEER_Q = range(5)
COUPLING_NONE, COUPLING_IDENTITY, COUPLING_ACKERMANN = 0.0, 1.0, 2.0

_f8_1 = numba.float64[::1]
_f8_2 = numba.float64[:, ::1]
_f8_3 = numba.float64[:, :, ::1]
_i8_1 = numba.int64[::1]
_i8_2 = numba.int64[:, ::1]
_OPTS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy", boundscheck=False)


@numba.njit(numba.types.UniTuple(numba.float64, 3)(numba.float64, numba.float64, numba.float64, numba.float64),
            **_OPTS)
def steering_angle_kernel(coupling, length, y, phi):
    """(φ^w, dφ^w/dφ, d²φ^w/dφ²) of one steered wheel for group angle φ [rad] (Tanner 2001 §2.1).

    identity: φ^w = φ.  Ackermann: cot φ^w = cot φ − y/l (l = x_w − x_rear, y = y_w [m]; Moshayedi 2022
    eq. 142), written as atan2(l sin φ, l cos φ − y sin φ) so it is smooth through φ = 0."""
    if coupling == COUPLING_IDENTITY:
        return phi, 1.0, 0.0
    s, c = math.sin(phi), math.cos(phi)
    den = length * c - y * s
    beta = math.atan2(length * s, den)
    d = length * length * s * s + den * den
    dd = -2.0 * length * y * math.cos(2.0 * phi) + y * y * math.sin(2.0 * phi)
    return beta, length * length / d, -length * length * dd / (d * d)


@numba.njit(numba.void(_f8_1, _f8_1, _i8_1, _f8_2, _i8_2, _f8_2, _f8_2, _i8_2, _i8_2,
                       _f8_2, _f8_1, _f8_1, _f8_1, _f8_1), **_OPTS)
def constrained_state_kernel(q, eta, dims, wf, wi, mob, cf, ci, qmap, S, sd, qd, qp, v):
    """S(q), Ṡη, q̇_seed, q_pin and v = S η at one state (Tanner 2001 eqs. 1–4, 20; derivation in nonholonomic.py).

    Inputs: seed coordinates q (n_seed,), reduced speeds η (n_eta,); the model's constants (``StateLayout``):
    dims, the fixed/steered wheel tables wf, wi, the mobility weights mob (δm, n_wheels), the castor tables
    cf = [s_x, s_y, 1/d, 1/r], ci = [swivel v, spin v, swivel seed, spin seed], and qmap rows
    (kind, seed index, q_pin index): kind 0 copies the angle, 1 writes (cos, sin).
    Outputs (overwritten): S (nv, n_eta), sd = Ṡη (nv,), qd = q̇_seed (n_seed,), qp (nq,), v (nv,).
    """
    nwf = wf.shape[0]
    dm = mob.shape[0]
    g0 = dims[ETA_GROUP0]
    X = np.empty((nwf, 3))
    Y = np.empty((nwf, 3))
    bdot = np.zeros(nwf)
    dbeta = np.zeros(nwf)
    ddbeta = np.zeros(nwf)
    for j in range(nwf):
        lx, ly = wf[j, WF_LX], wf[j, WF_LY]
        grp = wi[j, WI_GROUP]
        if grp >= 0:
            b, db, ddb = steering_angle_kernel(wf[j, WF_COUPLING], wf[j, WF_ACK_LENGTH], ly, q[3 + grp])
            dbeta[j], ddbeta[j] = db, ddb
            bdot[j] = db * eta[g0 + grp]
            qp[wi[j, WI_STEER_Q]] = b
        else:
            b = wf[j, WF_HEADING]
        c, s = math.cos(b), math.sin(b)
        X[j, 0], X[j, 1], X[j, 2] = c, s, lx * s - ly * c     # x_wᵀ V_j: longitudinal speed per twist
        Y[j, 0], Y[j, 1], Y[j, 2] = -s, c, lx * c + ly * s    # y_wᵀ V_j: lateral speed per twist
    R = np.zeros((dm, 3))                                      # mobility rows W X
    for i in range(dm):
        for j in range(nwf):
            w = mob[i, j]
            if w != 0.0:
                R[i, 0] += w * X[j, 0]
                R[i, 1] += w * X[j, 1]
                R[i, 2] += w * X[j, 2]
    # GᵀG over G = [Y; R] and its inverse (cofactors; symmetric positive definite by check_mobility)
    a00 = a01 = a02 = a11 = a12 = a22 = 0.0
    for j in range(nwf):
        a00 += Y[j, 0] * Y[j, 0]; a01 += Y[j, 0] * Y[j, 1]; a02 += Y[j, 0] * Y[j, 2]   # noqa: E702
        a11 += Y[j, 1] * Y[j, 1]; a12 += Y[j, 1] * Y[j, 2]; a22 += Y[j, 2] * Y[j, 2]   # noqa: E702
    for i in range(dm):
        a00 += R[i, 0] * R[i, 0]; a01 += R[i, 0] * R[i, 1]; a02 += R[i, 0] * R[i, 2]   # noqa: E702
        a11 += R[i, 1] * R[i, 1]; a12 += R[i, 1] * R[i, 2]; a22 += R[i, 2] * R[i, 2]   # noqa: E702
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    inv_det = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    i00, i01, i02 = c00 * inv_det, c01 * inv_det, c02 * inv_det
    i11, i12, i22 = c11 * inv_det, c12 * inv_det, c22 * inv_det
    # Σ = (GᵀG)⁻¹ Rᵀ (columns: twist per mobility speed) and the twist t = Σ ξ
    sig = np.empty((dm, 3))
    t0 = t1 = t2 = 0.0
    for i in range(dm):
        r0, r1, r2 = R[i, 0], R[i, 1], R[i, 2]
        sig[i, 0] = i00 * r0 + i01 * r1 + i02 * r2
        sig[i, 1] = i01 * r0 + i11 * r1 + i12 * r2
        sig[i, 2] = i02 * r0 + i12 * r1 + i22 * r2
        xi = eta[i]
        t0 += sig[i, 0] * xi; t1 += sig[i, 1] * xi; t2 += sig[i, 2] * xi   # noqa: E702
    Xt = np.empty(nwf)
    Yt = np.empty(nwf)
    for j in range(nwf):
        Xt[j] = X[j, 0] * t0 + X[j, 1] * t1 + X[j, 2] * t2
        Yt[j] = Y[j, 0] * t0 + Y[j, 1] * t1 + Y[j, 2] * t2
    # Gᵀ(Ġ t): lateral rows give −β̇ X_j·t, mobility rows Σ_j w_ij β̇_j Y_j·t; then Σ̇ ξ = −(GᵀG)⁻¹ Gᵀ Ġ t
    g0_ = g1_ = g2_ = 0.0
    for j in range(nwf):
        e = -bdot[j] * Xt[j]
        g0_ += Y[j, 0] * e; g1_ += Y[j, 1] * e; g2_ += Y[j, 2] * e   # noqa: E702
    for i in range(dm):
        e = 0.0
        for j in range(nwf):
            e += mob[i, j] * bdot[j] * Yt[j]
        g0_ += R[i, 0] * e; g1_ += R[i, 1] * e; g2_ += R[i, 2] * e   # noqa: E702
    td0 = -(i00 * g0_ + i01 * g1_ + i02 * g2_)
    td1 = -(i01 * g0_ + i11 * g1_ + i12 * g2_)
    td2 = -(i02 * g0_ + i12 * g1_ + i22 * g2_)

    S[:, :] = 0.0
    sd[:] = 0.0
    qd[:] = 0.0
    for i in range(dm):
        S[0, i], S[1, i], S[2, i] = sig[i, 0], sig[i, 1], sig[i, 2]
    sd[0], sd[1], sd[2] = td0, td1, td2
    for j in range(nwf):                                       # spins: ṡ = x_wᵀ V_j t / r (eq. 4)
        ir = wf[j, WF_INV_R]
        iv = wi[j, WI_SPIN_V]
        for i in range(dm):
            S[iv, i] = (X[j, 0] * sig[i, 0] + X[j, 1] * sig[i, 1] + X[j, 2] * sig[i, 2]) * ir
        sd[iv] = (bdot[j] * Yt[j] + X[j, 0] * td0 + X[j, 1] * td1 + X[j, 2] * td2) * ir
        qd[wi[j, WI_SPIN_SEED]] = Xt[j] * ir
        grp = wi[j, WI_GROUP]
        if grp >= 0:                                           # steering joints: β̇ = (dφ^w/dφ) φ̇
            sv = wi[j, WI_STEER_V]
            S[sv, g0 + grp] = dbeta[j]
            pd = eta[g0 + grp]
            sd[sv] = ddbeta[j] * pd * pd
    for k in range(cf.shape[0]):                               # castors: swivel and spin from the trail
        sx, sy, inv_d, inv_r = cf[k, 0], cf[k, 1], cf[k, 2], cf[k, 3]
        psi = q[ci[k, 2]]
        c, s = math.cos(psi), math.sin(psi)
        xc0, xc1, xc2 = c, s, sx * s - sy * c
        yc0, yc1, yc2 = -s, c, sx * c + sy * s
        w0, w1, w2 = yc0 * inv_d, yc1 * inv_d, yc2 * inv_d - 1.0     # ψ̇ = w · t
        psidot = w0 * t0 + w1 * t1 + w2 * t2
        xct = xc0 * t0 + xc1 * t1 + xc2 * t2
        yct = yc0 * t0 + yc1 * t1 + yc2 * t2
        vs, vp = ci[k, 0], ci[k, 1]
        for i in range(dm):
            S[vs, i] = w0 * sig[i, 0] + w1 * sig[i, 1] + w2 * sig[i, 2]
            S[vp, i] = (xc0 * sig[i, 0] + xc1 * sig[i, 1] + xc2 * sig[i, 2]) * inv_r
        sd[vs] = (-psidot * xct + yc0 * td0 + yc1 * td1 + yc2 * td2) * inv_d - td2
        sd[vp] = (psidot * yct + xc0 * td0 + xc1 * td1 + xc2 * td2) * inv_r
        qd[ci[k, 2]] = psidot
        qd[ci[k, 3]] = xct * inv_r
    n_arm, a0, e0, s0 = dims[N_ARM], dims[ARM_V0], dims[ETA_ARM0], dims[SEED_ARM0]
    for i in range(n_arm):
        S[a0 + i, e0 + i] = 1.0
        qd[s0 + i] = eta[e0 + i]
    th = q[2]
    ct, st = math.cos(th), math.sin(th)
    qd[0] = ct * t0 - st * t1
    qd[1] = st * t0 + ct * t1
    qd[2] = t2
    for g in range(dims[N_GROUPS]):
        qd[3 + g] = eta[g0 + g]
    # Pinocchio configuration: planar (x, y, cos θ, sin θ), steering angles (above), continuous joints, arm
    qp[0], qp[1], qp[2], qp[3] = q[0], q[1], ct, st
    for r in range(qmap.shape[0]):
        a = q[qmap[r, 1]]
        iq = qmap[r, 2]
        if qmap[r, 0] == 0:
            qp[iq] = a
        else:
            qp[iq] = math.cos(a)
            qp[iq + 1] = math.sin(a)
    nv, ne = dims[NV], dims[N_ETA]
    for r in range(nv):
        acc = 0.0
        for c_ in range(ne):
            acc += S[r, c_] * eta[c_]
        v[r] = acc


@numba.njit(**_OPTS)
def _cholesky_in_place(L, n):
    """Lower Cholesky factor of the symmetric L[:n, :n] in place (upper part ignored); 0 or the failing pivot + 1."""
    for j in range(n):
        d = L[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return j + 1
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, n):
            acc = L[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / d
    return 0


@numba.njit(**_OPTS)
def _cholesky_solve_columns(L, B, X):
    """X = (L Lᵀ)⁻¹ B column by column (L lower, n × n; B, X n × k)."""
    n, k = B.shape
    for c in range(k):
        for i in range(n):
            acc = B[i, c]
            for j in range(i):
                acc -= L[i, j] * X[j, c]
            X[i, c] = acc / L[i, i]
        for i in range(n - 1, -1, -1):
            acc = X[i, c]
            for j in range(i + 1, n):
                acc -= L[j, i] * X[j, c]
            X[i, c] = acc / L[i, i]


@numba.njit(numba.int64(_f8_2, _f8_2, _f8_1, _f8_2, _f8_2, _f8_1, _f8_2, _f8_1, numba.int64, numba.int64, _f8_1),
            **_OPTS)
def reduced_forward_dynamics_kernel(S, M, bias, joint, group, u, J, W, f0, f1, eta_dot):
    """η̇ from Tanner 2001 eq. (20) on the free reduced speeds f0:f1 (the others locked, η̇ = 0):

        Q_ff η̇_f = S_fᵀ (joint u − bias + Jᵀ W) + (group u)_f,   Q_ff = S_fᵀ M S_f,

    bias = M Ṡη + C v + G [N, N m] (RNEA at v̇ = Ṡη), J the (6, nv) end-effector Jacobian and W its load
    (pass an empty W for none).  Cholesky of Q_ff (small, dense, in source order).  Returns 0, or k + 1 when
    the k-th pivot of Q_ff is not positive (Q not positive definite; LAPACK's convention)."""
    nv = S.shape[0]
    n = f1 - f0
    tau = np.empty(nv)
    for r in range(nv):
        acc = -bias[r]
        for k in range(u.shape[0]):
            acc += joint[r, k] * u[k]
        if W.shape[0]:
            for k in range(6):
                acc += J[k, r] * W[k]
        tau[r] = acc
    MS = np.empty((nv, n))
    for r in range(nv):
        for j in range(n):
            acc = 0.0
            for c in range(nv):
                acc += M[r, c] * S[c, f0 + j]
            MS[r, j] = acc
    L = np.empty((n, n))
    rhs = np.empty(n)
    for i in range(n):
        acc = 0.0
        for r in range(nv):
            acc += S[r, f0 + i] * tau[r]
        for k in range(u.shape[0]):
            acc += group[f0 + i, k] * u[k]
        rhs[i] = acc
        for j in range(i + 1):
            acc = 0.0
            for r in range(nv):
                acc += S[r, f0 + i] * MS[r, j]
            L[i, j] = acc
    info = _cholesky_in_place(L, n)     # Q = L Lᵀ
    if info:
        return info
    x = np.empty((n, 1))
    _cholesky_solve_columns(L, rhs.reshape(n, 1), x)
    eta_dot[:] = 0.0
    for i in range(n):
        eta_dot[f0 + i] = x[i, 0]
    return 0


@numba.njit(**_OPTS)
def _jacobi_svd(A):
    """One-sided Jacobi (Hestenes) SVD of A (m × n, m ≥ n): rotate column pairs of U = A (and V = I) until all
    are orthogonal; returns (U = [u_j σ_j] (m × n), σ (n,), V (n × n)).  Singular values to high relative
    accuracy; a handful of sweeps for the sizes here."""
    m, n = A.shape
    U = A.copy()
    V = np.eye(n)
    eps = 2.220446049250313e-16
    for _ in range(60):
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                alpha = beta = gamma = 0.0
                for i in range(m):
                    alpha += U[i, p] * U[i, p]
                    beta += U[i, q] * U[i, q]
                    gamma += U[i, p] * U[i, q]
                if gamma == 0.0 or abs(gamma) <= eps * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(m):
                    up, uq = U[i, p], U[i, q]
                    U[i, p], U[i, q] = c * up - s * uq, s * up + c * uq
                for i in range(n):
                    vp, vq = V[i, p], V[i, q]
                    V[i, p], V[i, q] = c * vp - s * vq, s * vp + c * vq
        if not rotated:
            break
    sigma = np.empty(n)
    for j in range(n):
        acc = 0.0
        for i in range(m):
            acc += U[i, j] * U[i, j]
        sigma[j] = math.sqrt(acc)
    return U, sigma, V


@numba.njit(**_OPTS)
def _pinv_tall(A):
    """pinv of A (m × n, m ≥ n): Σ_{σ_j > cutoff} v_j u_jᵀ / σ_j from ``_jacobi_svd``, cutoff = max(m, n) ε σ_max
    (numpy's default)."""
    m, n = A.shape
    U, sigma, V = _jacobi_svd(A)
    cutoff = max(m, n) * 2.220446049250313e-16 * (sigma.max() if n else 0.0)
    P = np.zeros((n, m))
    for j in range(n):
        if sigma[j] > cutoff:
            w = 1.0 / (sigma[j] * sigma[j])          # v_j (u_j σ_j)ᵀ / σ_j²
            for a in range(n):
                f = V[a, j] * w
                for b in range(m):
                    P[a, b] += f * U[b, j]
    return P


@numba.njit(_f8_2(_f8_3, _f8_3), **_OPTS)
def chordal_mean_rotation_kernel(R, R_ref):
    """The rotation nearest (Frobenius) to S = Σ_k R_k R_ref,kᵀ — the chordal mean of the relative rotations:
    S = U Σ Vᵀ, R = U diag(1, 1, det(U Vᵀ)) Vᵀ (Jacobi SVD; a zero singular value's column completed by a cross
    product)."""
    S = np.zeros((3, 3))
    for k in range(R.shape[0]):
        for a in range(3):
            for b in range(3):
                acc = 0.0
                for c in range(3):
                    acc += R[k, a, c] * R_ref[k, b, c]
                S[a, b] += acc
    Us, sigma, V = _jacobi_svd(S)
    U = np.empty((3, 3))
    order = np.argsort(-sigma)
    for jj in range(3):
        j = order[jj]
        for i in range(3):
            U[i, j] = Us[i, j] / sigma[j] if sigma[j] > 0.0 else 0.0
    j0, j1, j2 = order[0], order[1], order[2]
    if not sigma[j2] > 1e-12 * sigma[j0]:       # complete the basis: u_2 = u_0 × u_1
        U[0, j2] = U[1, j0] * U[2, j1] - U[2, j0] * U[1, j1]
        U[1, j2] = U[2, j0] * U[0, j1] - U[0, j0] * U[2, j1]
        U[2, j2] = U[0, j0] * U[1, j1] - U[1, j0] * U[0, j1]
    det = (U[0, 0] * (U[1, 1] * U[2, 2] - U[1, 2] * U[2, 1]) - U[0, 1] * (U[1, 0] * U[2, 2] - U[1, 2] * U[2, 0])
           + U[0, 2] * (U[1, 0] * U[2, 1] - U[1, 1] * U[2, 0]))
    detv = (V[0, 0] * (V[1, 1] * V[2, 2] - V[1, 2] * V[2, 1]) - V[0, 1] * (V[1, 0] * V[2, 2] - V[1, 2] * V[2, 0])
            + V[0, 2] * (V[1, 0] * V[2, 1] - V[1, 1] * V[2, 0]))
    out = np.zeros((3, 3))
    for jj in range(3):
        j = order[jj]
        d = 1.0 if jj < 2 else det * detv           # flip the weakest direction for a proper rotation
        for a in range(3):
            for b in range(3):
                out[a, b] += d * U[a, j] * V[b, j]
    return out


@numba.njit(_f8_2(_f8_2), **_OPTS)
def pinv_kernel(X):
    """Moore–Penrose pseudo-inverse of a small dense matrix (one-sided Jacobi SVD, numpy's default cutoff): the
    least-norm solves of the ground reactions, the actuator map B⁺ and the object's internal forces."""
    if X.shape[0] >= X.shape[1]:
        return _pinv_tall(X)
    return np.ascontiguousarray(_pinv_tall(np.ascontiguousarray(X.T)).T)


@numba.njit(numba.void(_f8_3, _f8_2, _f8_2, _f8_1, _f8_1, _f8_2, _f8_2, _f8_2, _f8_2), **_OPTS)
def ground_geometry_kernel(Jw, origins, axles, radius, com, A, heads, pts, normal_map):
    """The state-only part of the wheel ground reactions (``dynamics.wheel_ground_reactions``).

    Jw (w, 6, nv): every wheel center's Pinocchio Jacobian (world-aligned, at the center); origins (w, 3) the
    centers [m]; axles (w, 3) the spin axes y_w; radius (w,) [m]; com (3,) the mass center [m].
    Outputs: A (2w, nv) rolling constraints — row pair j is the (longitudinal, lateral) horizontal velocity of
    wheel j's material contact point, v_c = v_center + ω × (−r e_z), on (x_w, y_w) with x_w = y_w × e_z;
    heads (w, 3) x_w; pts (w, 3) contact points; normal_map (w, 3) the least-norm normal forces per
    [F_z, M_x, M_y] about the mass center: pinv([1; (p − c)_y; −(p − c)_x])."""
    nw, nv = Jw.shape[0], Jw.shape[2]
    G = np.empty((3, nw))
    for j in range(nw):
        r = radius[j]
        ax0, ax1, ax2 = axles[j, 0], axles[j, 1], axles[j, 2]
        h0, h1 = ax1, -ax0
        heads[j, 0], heads[j, 1], heads[j, 2] = h0, h1, 0.0
        for c in range(nv):
            c0 = Jw[j, 0, c] - r * Jw[j, 4, c]      # + r e_z × ω
            c1 = Jw[j, 1, c] + r * Jw[j, 3, c]
            c2 = Jw[j, 2, c]
            A[2 * j, c] = h0 * c0 + h1 * c1
            A[2 * j + 1, c] = ax0 * c0 + ax1 * c1 + ax2 * c2
        pts[j, 0], pts[j, 1], pts[j, 2] = origins[j, 0], origins[j, 1], origins[j, 2] - r
        G[0, j] = 1.0
        G[1, j] = pts[j, 1] - com[1]
        G[2, j] = -(pts[j, 0] - com[0])
    normal_map[:, :] = pinv_kernel(G)


@numba.njit(numba.void(_f8_2, _f8_2, _f8_1, _f8_1, _f8_1, _f8_2, _f8_1, _f8_2, _f8_1, _f8_1, _f8_2, _i8_1,
                       _f8_2, _f8_2, _f8_2, _f8_1, _f8_2, _f8_2, _f8_2, _f8_1, _f8_1,
                       _f8_1, _f8_1, _f8_1, _f8_1, _f8_1), **_OPTS)
def ground_reactions_kernel(S, M, bias, sdot_eta, v, joint, u, J, W, eta_dot, P, rows, heads, axles, pts, com,
                            Ag, dAg, normal_map, weight, p_ee, lon, lat, normal, dhg, residual):
    """Every wheel's ground reaction at one state (``dynamics.wheel_ground_reactions`` gives the derivation).

    v̇ = S η̇ + Ṡη; r = M v̇ + C v + G − joint u − Jᵀ W = bias + M S η̇ − joint u − Jᵀ W; tangential
    λ = P r[rows] (lon, lat per wheel); ḣ_G = Ag v̇ + dAg v; the normals close the vertical force and the
    horizontal moments about the mass center c: ḣ_G = weight + W + Σ_j (F_j, (p_j − c) × F_j) (+ the moment of
    W at p_ee).  Pass an empty J and W = 0 for no end-effector load.  Outputs lon, lat, normal (w,) [N],
    dhg (6,) [N, N m], residual (6,): what the reactions leave unexplained (≈ 0)."""
    nv, ne, nw = S.shape[0], S.shape[1], pts.shape[0]
    sed = np.empty(nv)
    for r in range(nv):
        acc = 0.0
        for c in range(ne):
            acc += S[r, c] * eta_dot[c]
        sed[r] = acc
    res = np.empty(nv)
    for r in range(nv):
        acc = bias[r]
        for c in range(nv):
            acc += M[r, c] * sed[c]
        for k in range(u.shape[0]):
            acc -= joint[r, k] * u[k]
        if J.shape[0]:
            for k in range(6):
                acc -= J[k, r] * W[k]
        res[r] = acc
    for j in range(nw):
        a0 = a1 = 0.0
        for i in range(rows.shape[0]):
            a0 += P[2 * j, i] * res[rows[i]]
            a1 += P[2 * j + 1, i] * res[rows[i]]
        lon[j], lat[j] = a0, a1
    for k in range(6):
        acc = 0.0
        for c in range(nv):
            acc += Ag[k, c] * (sed[c] + sdot_eta[c]) + dAg[k, c] * v[c]
        dhg[k] = acc
    known = np.zeros(6)
    known[0], known[1], known[2] = weight[0] + W[0], weight[1] + W[1], weight[2] + W[2]
    e0, e1, e2 = p_ee[0] - com[0], p_ee[1] - com[1], p_ee[2] - com[2]
    known[3] = e1 * W[2] - e2 * W[1] + W[3]
    known[4] = e2 * W[0] - e0 * W[2] + W[4]
    known[5] = e0 * W[1] - e1 * W[0] + W[5]
    for j in range(nw):
        f0 = lon[j] * heads[j, 0] + lat[j] * axles[j, 0]
        f1 = lon[j] * heads[j, 1] + lat[j] * axles[j, 1]
        f2 = lon[j] * heads[j, 2] + lat[j] * axles[j, 2]
        r0, r1, r2 = pts[j, 0] - com[0], pts[j, 1] - com[1], pts[j, 2] - com[2]
        known[0] += f0; known[1] += f1; known[2] += f2   # noqa: E702
        known[3] += r1 * f2 - r2 * f1
        known[4] += r2 * f0 - r0 * f2
        known[5] += r0 * f1 - r1 * f0
    n2, n3, n4 = dhg[2] - known[2], dhg[3] - known[3], dhg[4] - known[4]
    for j in range(nw):
        normal[j] = normal_map[j, 0] * n2 + normal_map[j, 1] * n3 + normal_map[j, 2] * n4
    for k in range(6):
        residual[k] = dhg[k] - known[k]
    for j in range(nw):
        residual[2] -= normal[j]
        residual[3] -= (pts[j, 1] - com[1]) * normal[j]
        residual[4] += (pts[j, 0] - com[0]) * normal[j]


@numba.njit(numba.int64(_f8_2, _f8_2, _f8_1, _f8_1, _f8_1, _f8_2, _f8_2, _f8_1, _f8_1), **_OPTS)
def operational_space_kernel(Q, J, f, g, jdot_eta, Lam, Jbar, mu, nu):
    """Tanner 2001 eq. (21) from the reduced terms: Λ = (J Q⁻¹ Jᵀ)⁻¹ (symmetrized), J̄ = Q⁻¹ Jᵀ Λ,
    μ = J̄ᵀ f − Λ J̇η, ν = J̄ᵀ g (Q n × n, J 6 × n).  Two Cholesky factorizations; returns 0, 1 when Q is not
    positive definite, 2 when J Q⁻¹ Jᵀ is not (a singular end-effector Jacobian)."""
    n = Q.shape[0]
    L = Q.copy()
    if _cholesky_in_place(L, n):
        return 1
    Jt = np.ascontiguousarray(J.T)
    X = np.empty((n, 6))
    _cholesky_solve_columns(L, Jt, X)                  # Q⁻¹ Jᵀ
    Li = np.empty((6, 6))                              # Λ⁻¹ = J Q⁻¹ Jᵀ
    for a in range(6):
        for b in range(6):
            acc = 0.0
            for k in range(n):
                acc += J[a, k] * X[k, b]
            Li[a, b] = acc
    for a in range(6):
        for b in range(a):
            Li[a, b] = Li[b, a] = 0.5 * (Li[a, b] + Li[b, a])
    if _cholesky_in_place(Li, 6):
        return 2
    _cholesky_solve_columns(Li, np.eye(6), Lam)
    for a in range(6):
        for b in range(a):
            Lam[a, b] = Lam[b, a] = 0.5 * (Lam[a, b] + Lam[b, a])
    for k in range(n):
        for b in range(6):
            acc = 0.0
            for a in range(6):
                acc += X[k, a] * Lam[a, b]
            Jbar[k, b] = acc
    for b in range(6):
        m_ = 0.0
        v_ = 0.0
        for k in range(n):
            m_ += Jbar[k, b] * f[k]
            v_ += Jbar[k, b] * g[k]
        for a in range(6):
            m_ -= Lam[b, a] * jdot_eta[a]
        mu[b] = m_
        nu[b] = v_
    return 0


KERNELS = (steering_angle_kernel, constrained_state_kernel, reduced_forward_dynamics_kernel, ground_geometry_kernel,
           pinv_kernel, ground_reactions_kernel, operational_space_kernel, chordal_mean_rotation_kernel)


def cache_report(kernels=KERNELS) -> list[tuple[str, int, int]]:
    """(name, cache hits, cache misses) of every kernel in this process."""
    return [(k.py_func.__name__, sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values()))
            for k in kernels]


def print_cache_report(kernels=KERNELS) -> None:
    for name, hits, misses in cache_report(kernels):
        print(f"numba kernel {name}: {'loaded from' if hits and not misses else 'compiled into'} "
              f"{numba.config.CACHE_DIR or 'the default cache'}")


if __name__ == "__main__":   # make venv: compile (or load) every kernel into the cache
    print_cache_report()
