"""SO(3) and the polar decomposition, batched and compiled (numba; the cache and rules of ``mm_dynamics.kernels``):
the one implementation the element kernels (``kernels``) and the integrator use.

Conventions: rotation vectors θ [rad] in world axes, R ← exp(S(θ)) R (spatial increments), S(θ) the skew matrix
(S(θ) v = θ × v).  Functions with a leading underscore are compiled helpers for other kernels (inlined there);
``rotation_exp`` is the Python entry point.
"""

from __future__ import annotations

import math

from mm_dynamics.kernels import _OPTS, _f8_2, _f8_3  # sets NUMBA_CACHE_DIR before numba is imported

import numba  # noqa: E402
import numpy as np  # noqa: E402


@numba.njit(**_OPTS)
def _exp_so3(t0, t1, t2, E):
    """Rodrigues: E (3, 3) = exp(S(θ)) = I + s S + c S², s = sin|θ|/|θ|, c = (1 − cos|θ|)/|θ|² (series below
    1e-8 rad), S² = θ θᵀ − |θ|² I."""
    tt = t0 * t0 + t1 * t1 + t2 * t2
    ang = math.sqrt(tt)
    if ang < 1e-8:
        s, c = 1.0 - tt / 6.0, 0.5 - tt / 24.0
    else:
        s, c = math.sin(ang) / ang, (1.0 - math.cos(ang)) / tt
    E[0, 0] = 1.0 + c * (t0 * t0 - tt)
    E[1, 1] = 1.0 + c * (t1 * t1 - tt)
    E[2, 2] = 1.0 + c * (t2 * t2 - tt)
    E[0, 1] = -s * t2 + c * t0 * t1
    E[1, 0] = s * t2 + c * t0 * t1
    E[0, 2] = s * t1 + c * t0 * t2
    E[2, 0] = -s * t1 + c * t0 * t2
    E[1, 2] = -s * t0 + c * t1 * t2
    E[2, 1] = s * t0 + c * t1 * t2


@numba.njit(**_OPTS)
def _rotate_left(E, R0, R1):
    """R1 (3, 3) = E R0."""
    for i in range(3):
        for j in range(3):
            R1[i, j] = E[i, 0] * R0[0, j] + E[i, 1] * R0[1, j] + E[i, 2] * R0[2, j]


@numba.njit(numba.void(_f8_2, _f8_3), **_OPTS)
def so3_exp_kernel(theta, out):
    """out (n, 3, 3) = exp(S(θ_i)) for rotation vectors θ (n, 3) [rad] (Rodrigues, :func:`_exp_so3`)."""
    for i in range(theta.shape[0]):
        _exp_so3(theta[i, 0], theta[i, 1], theta[i, 2], out[i])


@numba.njit(**_OPTS)
def _log_so3(M, out, row):
    """Rotation vector θ (|θ| ≤ π) of the rotation M (3 × 3) into out[row] (3,): the skew part for small and moderate
    angles (series below 1e-4 rad), the axis from the symmetric part beyond 2π/3 (the skew part vanishes at π)."""
    v0 = 0.5 * (M[2, 1] - M[1, 2])
    v1 = 0.5 * (M[0, 2] - M[2, 0])
    v2 = 0.5 * (M[1, 0] - M[0, 1])
    c = min(1.0, max(-1.0, 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0)))
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    t = math.atan2(s, c)
    if t < 1e-4:
        fac = 1.0 + t * t / 6.0 + 7.0 * t ** 4 / 360.0
    else:
        fac = t / s
    out[row, 0], out[row, 1], out[row, 2] = v0 * fac, v1 * fac, v2 * fac
    if c < -0.5:
        k, best = 0, -math.inf
        for i in range(3):                       # the largest diagonal entry of (sym(M) − c I)/(1 − c)
            d = (M[i, i] - c) / (1.0 - c)
            if d > best:
                k, best = i, d
        n0 = (0.5 * (M[0, k] + M[k, 0]) - (c if k == 0 else 0.0)) / (1.0 - c)
        n1 = (0.5 * (M[1, k] + M[k, 1]) - (c if k == 1 else 0.0)) / (1.0 - c)
        n2 = (0.5 * (M[2, k] + M[k, 2]) - (c if k == 2 else 0.0)) / (1.0 - c)
        nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        sign = -1.0 if n0 * v0 + n1 * v1 + n2 * v2 < 0.0 else 1.0
        f = sign * t / nn
        out[row, 0], out[row, 1], out[row, 2] = n0 * f, n1 * f, n2 * f


@numba.njit(inline="always", **_OPTS)
def _jinv_coeffs(t):
    """(c(t), c'(t)/t) with c = 1/t² − cot(t/2)/(2t), the inverse left Jacobian's coefficient (series below
    0.02 rad)."""
    if t < 2e-2:
        t2 = t * t
        return (1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 ** 3 / 1209600.0,
                1.0 / 360.0 + t2 / 7560.0 + t2 * t2 / 201600.0)
    h = 0.5 * t
    sh = math.sin(h)
    cot = math.cos(h) / sh
    return (1.0 / t ** 2 - cot / (2.0 * t),
            (-2.0 / t ** 3 + cot / (2.0 * t ** 2) + 1.0 / (4.0 * t * sh ** 2)) / t)


@numba.njit(inline="always", **_OPTS)
def _jl_inv(V, row, c, J, slot):
    """Inverse left Jacobian T_s⁻¹(θ) = I − ½ S(θ) + c S(θ)² of θ = V[row] into J[slot] (3 × 3): δθ = T_s⁻¹ δw for
    δR = S(δw) R (S(θ)² = θ θᵀ − |θ|² I)."""
    a, b, d = V[row, 0], V[row, 1], V[row, 2]
    tt = a * a + b * b + d * d
    for i in range(3):
        for j in range(3):
            J[slot, i, j] = c * V[row, i] * V[row, j]
        J[slot, i, i] += 1.0 - c * tt
    J[slot, 0, 1] += 0.5 * d
    J[slot, 1, 0] -= 0.5 * d
    J[slot, 0, 2] -= 0.5 * b
    J[slot, 2, 0] += 0.5 * b
    J[slot, 1, 2] += 0.5 * a
    J[slot, 2, 1] -= 0.5 * a


TET_NEWTON_TOL = 4.5e-8     # det X − 1 below this: one more Newton step leaves an error ≤ 1e-15
TET_NEWTON_MAXIT = 30
TET_DET_SVD = 1e-6          # det F below this -> SVD path with reflection fix
TET_DET_SPATIAL = 0.05      # det F below this -> damping uses R g_a instead of F⁻ᵀ g_a


@numba.njit(inline="always", **_OPTS)
def _cof_det(X, C):
    """Cofactor matrix C (3, 3) of X (C = det X · X⁻ᵀ); returns det X."""
    C[0, 0] = X[1, 1] * X[2, 2] - X[1, 2] * X[2, 1]
    C[0, 1] = X[1, 2] * X[2, 0] - X[1, 0] * X[2, 2]
    C[0, 2] = X[1, 0] * X[2, 1] - X[1, 1] * X[2, 0]
    C[1, 0] = X[2, 1] * X[0, 2] - X[2, 2] * X[0, 1]
    C[1, 1] = X[2, 2] * X[0, 0] - X[2, 0] * X[0, 2]
    C[1, 2] = X[2, 0] * X[0, 1] - X[2, 1] * X[0, 0]
    C[2, 0] = X[0, 1] * X[1, 2] - X[0, 2] * X[1, 1]
    C[2, 1] = X[0, 2] * X[1, 0] - X[0, 0] * X[1, 2]
    C[2, 2] = X[0, 0] * X[1, 1] - X[0, 1] * X[1, 0]
    return X[0, 0] * C[0, 0] + X[0, 1] * C[0, 1] + X[0, 2] * C[0, 2]


@numba.njit(**_OPTS)
def _polar_rotation(F, cofF, detF, X, C, R):
    """Rotation R (3, 3) of the polar decomposition F = R S (``elements.tet``, Higham 1986): Newton
    X ← ½(γX + γ⁻¹X⁻ᵀ) from X = F with the determinant scaling γ = det^(−1/3) in the first step; every later
    iterate has singular values ≥ 1, so ‖X − R‖₂ ≤ det X − 1: stop without a step at det − 1 ≤ 1e-15, after the step
    taken at det − 1 ≤ 4.5e-8.  det F ≤ 1e-6 (inverted, flat) or no convergence in 30 steps: SVD F = U Σ Vᵀ with
    the reflection fix (the column of U of the smallest singular value negated when det(U Vᵀ) < 0), so R is always
    proper.  cofF, detF: cofactors and determinant of F."""
    ok = detF > TET_DET_SVD
    if ok:
        g = np.cbrt(detF)
        a, b = 0.5 / g, 0.5 * g / detF
        for i in range(3):
            for j in range(3):
                X[i, j] = a * F[i, j] + b * cofF[i, j]
        ok = False
        for _ in range(TET_NEWTON_MAXIT):
            d = _cof_det(X, C)
            err = d - 1.0
            if err <= 1e-15:
                ok = True
                break
            c = 0.5 / d
            for i in range(3):
                for j in range(3):
                    X[i, j] = 0.5 * X[i, j] + c * C[i, j]
            if err <= TET_NEWTON_TOL:
                ok = True
                break
        if not ok and _cof_det(X, C) - 1.0 <= TET_NEWTON_TOL:
            ok = True
    if ok:
        for i in range(3):
            for j in range(3):
                R[i, j] = X[i, j]
        return
    U, _, Vt = np.linalg.svd(F)
    for i in range(3):
        for j in range(3):
            R[i, j] = U[i, 0] * Vt[0, j] + U[i, 1] * Vt[1, j] + U[i, 2] * Vt[2, j]
    if _cof_det(R, C) < 0.0:
        for i in range(3):
            U[i, 2] = -U[i, 2]
        for i in range(3):
            for j in range(3):
                R[i, j] = U[i, 0] * Vt[0, j] + U[i, 1] * Vt[1, j] + U[i, 2] * Vt[2, j]


def rotation_exp(theta: np.ndarray) -> np.ndarray:
    """Rodrigues: exp(S(θ)) for θ (..., 3) [rad] → (..., 3, 3) (:func:`so3_exp_kernel`)."""
    theta = np.asarray(theta, float)
    flat = np.ascontiguousarray(theta.reshape(-1, 3))
    out = np.empty((flat.shape[0], 3, 3))
    so3_exp_kernel(flat, out)
    return out.reshape(theta.shape[:-1] + (3, 3))
