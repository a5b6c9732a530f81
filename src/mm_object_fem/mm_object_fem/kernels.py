"""Compiled kernels of the object model (numba; the cache and rules of ``mm_dynamics.kernels``: explicit
signatures, ``cache=True``, no fastmath).  The element modules document the formulas; these are their only
implementation."""

from __future__ import annotations

import math

from mm_dynamics.kernels import _OPTS, _f8_1, _f8_2  # sets NUMBA_CACHE_DIR before numba is imported

import numba  # noqa: E402
import numpy as np  # noqa: E402

SECTION_RECTANGLE, SECTION_ROUND = 0, 1


@numba.njit(**_OPTS)
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@numba.njit(_f8_1(_f8_2, numba.int64, numba.float64, numba.float64, numba.float64, numba.float64, _f8_2), **_OPTS)
def beam_von_mises_kernel(s, kind, inv_area, k_y, k_z, tau_per_T, grad):
    """Maximum von Mises stress [Pa] of beam elements from their end resultants s (E, 8) = [N, T, M_y, M_z] ×
    (end a, end b) [N, N m], and (when ``grad`` has E rows) its gradient in s.

    Per end: σ = |N|/A + |M_y| c_z/I_y + |M_z| c_y/I_z (rectangle: the worst corner; k_z = c_z/I_y,
    k_y = c_y/I_z) or |N|/A + r_o √(M_y² + M_z²)/I (round: k_y = k_z = r_o/I), τ = |T| τ/T, vm = √(σ² + 3τ²);
    the element's value is the larger end's (the first on a tie).  Gradient at that end: (σ ∂σ + 3τ ∂τ)/vm,
    sign(·) at the kinks (0 at a zero resultant, the central difference there), zero where vm = 0."""
    E = s.shape[0]
    vm = np.empty(E)
    want = grad.shape[0] > 0
    for e in range(E):
        best, b_end, b_sig, b_tau, b_m = -1.0, 0, 0.0, 0.0, 0.0
        for end in range(2):
            o = 4 * end
            N, T, My, Mz = s[e, o], s[e, o + 1], s[e, o + 2], s[e, o + 3]
            if kind == SECTION_RECTANGLE:
                M = 0.0
                sig = abs(N) * inv_area + abs(My) * k_z + abs(Mz) * k_y
            else:
                M = math.hypot(My, Mz)
                sig = abs(N) * inv_area + k_z * M
            tau = abs(T) * tau_per_T
            v = math.sqrt(sig * sig + 3.0 * (tau * tau))
            if v > best:
                best, b_end, b_sig, b_tau, b_m = v, end, sig, tau, M
        vm[e] = best
        if want:
            for c in range(8):
                grad[e, c] = 0.0
            if best > 0.0:
                o = 4 * b_end
                N, T, My, Mz = s[e, o], s[e, o + 1], s[e, o + 2], s[e, o + 3]
                r = b_sig / best
                grad[e, o] = r * _sign(N) * inv_area
                grad[e, o + 1] = 3.0 * (b_tau / best) * _sign(T) * tau_per_T
                if kind == SECTION_RECTANGLE:
                    grad[e, o + 2] = r * _sign(My) * k_z
                    grad[e, o + 3] = r * _sign(Mz) * k_y
                elif b_m > 0.0:
                    grad[e, o + 2] = r * k_z * My / b_m
                    grad[e, o + 3] = r * k_z * Mz / b_m
    return vm


@numba.njit(_f8_1(_f8_2, _f8_2), **_OPTS)
def tet_von_mises_kernel(s, grad):
    """von Mises stress [Pa] of tetrahedra from their stress s (E, 6) = [σ_xx, σ_yy, σ_zz, σ_xy, σ_yz, σ_xz]:
    √(½((σ_xx − σ_yy)² + (σ_yy − σ_zz)² + (σ_zz − σ_xx)²) + 3(σ_xy² + σ_yz² + σ_xz²)), and (when ``grad`` has
    E rows) its gradient: (2σ_xx − σ_yy − σ_zz)/(2 vm) (cyclically), 3τ/vm; zero where vm = 0."""
    E = s.shape[0]
    vm = np.empty(E)
    want = grad.shape[0] > 0
    for e in range(E):
        a, b, c = s[e, 0], s[e, 1], s[e, 2]
        d, f, g = s[e, 3], s[e, 4], s[e, 5]
        v = math.sqrt(0.5 * ((a - b) ** 2 + (b - c) ** 2 + (c - a) ** 2) + 3.0 * (d ** 2 + f ** 2 + g ** 2))
        vm[e] = v
        if want:
            inv = 1.0 / v if v > 0.0 else 0.0
            grad[e, 0] = (2.0 * a - b - c) * (0.5 * inv)
            grad[e, 1] = (2.0 * b - c - a) * (0.5 * inv)
            grad[e, 2] = (2.0 * c - a - b) * (0.5 * inv)
            grad[e, 3] = 3.0 * d * inv
            grad[e, 4] = 3.0 * f * inv
            grad[e, 5] = 3.0 * g * inv
    return vm


@numba.njit(**_OPTS)
def _log_so3(M, out):
    """Rotation vector θ (|θ| ≤ π) of the rotation M (3 × 3) into out (3,): the skew part for small and moderate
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
    out[0], out[1], out[2] = v0 * fac, v1 * fac, v2 * fac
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
        out[0], out[1], out[2] = n0 * f, n1 * f, n2 * f


@numba.njit(**_OPTS)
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


@numba.njit(**_OPTS)
def _jl_inv(th, c, J):
    """Inverse left Jacobian T_s⁻¹(θ) = I − ½ S(θ) + c S(θ)² into J (3 × 3): δθ = T_s⁻¹ δw for δR = S(δw) R."""
    a, b, d = th[0], th[1], th[2]
    S = np.array([[0.0, -d, b], [d, 0.0, -a], [-b, a, 0.0]])
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += S[i, k] * S[k, j]
            J[i, j] = (1.0 if i == j else 0.0) - 0.5 * S[i, j] + c * acc


_f8_3 = numba.float64[:, :, ::1]
_f8_4 = numba.float64[:, :, :, ::1]


@numba.njit(numba.int64(_f8_2, _f8_3, numba.int64[:, ::1], _f8_2, _f8_3, _f8_1,
                        _f8_3, _f8_4, _f8_2, _f8_2, _f8_3, _f8_3, _f8_3), **_OPTS)
def beam_kinematics_kernel(x, R, seg, y0, frames0, lengths0, V, M3, SC, p, Om, B, Bl):
    """Co-rotational kinematics of every beam element at nodal positions x (N, 3) [m] and orientations R
    (N, 3, 3) (``elements.beam.CorotationalBeams._kinematics`` documents the quantities; Battini & Pacoste 2002).

    Per element (a, b): chord d = x_b − x_a, l = ‖d‖, r₁ = d/l; q = ½(R_a + R_b) y₀ (reference local y carried
    by the nodes), r₃ = r₁ × q/‖·‖, r₂ = r₃ × r₁, R_r = [r₁ r₂ r₃]; nodal section triads T_i = R_i F₀ and local
    rotations θ̄_i = log(R_rᵀ T_i); the frame spin's local rows Ω (3 × 12), B (7 × 12) mapping world DOF
    increments to [δl, δθ̄_a (spins), δθ̄_b], and B_l with the inverse left Jacobians applied; p = [l − l₀, θ̄_a,
    θ̄_b].  Outputs: V (E, 10, 3) = [x_a, x_b, r₁, r₂, r₃, q_a, q_b, q, θ̄_a, θ̄_b]; M3 (E, 5, 3, 3) = [R_r, T_a,
    T_b, T_s⁻¹(θ̄_a), T_s⁻¹(θ̄_b)]; SC (E, 7) = [l, q₁, q₂, c_a, c_b, c'_a/t, c'_b/t]; p (E, 7); Om (E, 3, 12);
    B, Bl (E, 7, 12).  Returns 0, or e + 1 for the first element of zero current length."""
    E = seg.shape[0]
    Ma = np.empty((3, 3))
    Mb = np.empty((3, 3))
    for e in range(E):
        ia, ib = seg[e, 0], seg[e, 1]
        xa, xb = V[e, 0], V[e, 1]
        r1, r2, r3 = V[e, 2], V[e, 3], V[e, 4]
        qa, qb, q = V[e, 5], V[e, 6], V[e, 7]
        tha, thb = V[e, 8], V[e, 9]
        Rr, Ta, Tb, Jia, Jib = M3[e, 0], M3[e, 1], M3[e, 2], M3[e, 3], M3[e, 4]
        for i in range(3):
            xa[i], xb[i] = x[ia, i], x[ib, i]
        d0, d1, d2 = xb[0] - xa[0], xb[1] - xa[1], xb[2] - xa[2]
        l = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if not l > 0.0:
            return e + 1
        r1[0], r1[1], r1[2] = d0 / l, d1 / l, d2 / l
        for i in range(3):
            sa = sb = 0.0
            for j in range(3):
                sa += R[ia, i, j] * y0[e, j]
                sb += R[ib, i, j] * y0[e, j]
            qa[i], qb[i] = sa, sb
            q[i] = 0.5 * (sa + sb)
        r3[0] = r1[1] * q[2] - r1[2] * q[1]
        r3[1] = r1[2] * q[0] - r1[0] * q[2]
        r3[2] = r1[0] * q[1] - r1[1] * q[0]
        n3 = math.sqrt(r3[0] * r3[0] + r3[1] * r3[1] + r3[2] * r3[2])
        r3[0], r3[1], r3[2] = r3[0] / n3, r3[1] / n3, r3[2] / n3
        r2[0] = r3[1] * r1[2] - r3[2] * r1[1]
        r2[1] = r3[2] * r1[0] - r3[0] * r1[2]
        r2[2] = r3[0] * r1[1] - r3[1] * r1[0]
        for i in range(3):
            Rr[i, 0], Rr[i, 1], Rr[i, 2] = r1[i], r2[i], r3[i]
        for i in range(3):
            for j in range(3):
                sa = sb = 0.0
                for k in range(3):
                    sa += R[ia, i, k] * frames0[e, k, j]
                    sb += R[ib, i, k] * frames0[e, k, j]
                Ta[i, j], Tb[i, j] = sa, sb
        for i in range(3):
            for j in range(3):
                sa = sb = 0.0
                for k in range(3):
                    sa += Rr[k, i] * Ta[k, j]
                    sb += Rr[k, i] * Tb[k, j]
                Ma[i, j], Mb[i, j] = sa, sb
        _log_so3(Ma, tha)
        _log_so3(Mb, thb)
        q1 = r1[0] * q[0] + r1[1] * q[1] + r1[2] * q[2]
        q2 = r2[0] * q[0] + r2[1] * q[1] + r2[2] * q[2]
        il = 1.0 / l
        Om[e, :, :] = 0.0
        for i in range(3):
            Om[e, 1, i] = r3[i] * il
            Om[e, 1, 6 + i] = -r3[i] * il
            Om[e, 2, i] = -r2[i] * il
            Om[e, 2, 6 + i] = r2[i] * il
        ratio = q1 / q2
        for c in range(12):
            Om[e, 0, c] = ratio * Om[e, 1, c]
        h2 = 2.0 * q2
        Om[e, 0, 3] += (qa[1] * r3[2] - qa[2] * r3[1]) / h2
        Om[e, 0, 4] += (qa[2] * r3[0] - qa[0] * r3[2]) / h2
        Om[e, 0, 5] += (qa[0] * r3[1] - qa[1] * r3[0]) / h2
        Om[e, 0, 9] += (qb[1] * r3[2] - qb[2] * r3[1]) / h2
        Om[e, 0, 10] += (qb[2] * r3[0] - qb[0] * r3[2]) / h2
        Om[e, 0, 11] += (qb[0] * r3[1] - qb[1] * r3[0]) / h2
        B[e, :, :] = 0.0
        for i in range(3):
            B[e, 0, i] = -r1[i]
            B[e, 0, 6 + i] = r1[i]
            for j in range(3):
                B[e, 1 + i, 3 + j] = Rr[j, i]
                B[e, 4 + i, 9 + j] = Rr[j, i]
        for i in range(3):
            for c in range(12):
                B[e, 1 + i, c] -= Om[e, i, c]
                B[e, 4 + i, c] -= Om[e, i, c]
        ta = math.sqrt(tha[0] * tha[0] + tha[1] * tha[1] + tha[2] * tha[2])
        tb = math.sqrt(thb[0] * thb[0] + thb[1] * thb[1] + thb[2] * thb[2])
        ca, dca = _jinv_coeffs(ta)
        cb, dcb = _jinv_coeffs(tb)
        _jl_inv(tha, ca, Jia)
        _jl_inv(thb, cb, Jib)
        SC[e, 0], SC[e, 1], SC[e, 2], SC[e, 3], SC[e, 4], SC[e, 5], SC[e, 6] = l, q1, q2, ca, cb, dca, dcb
        p[e, 0] = l - lengths0[e]
        for i in range(3):
            p[e, 1 + i], p[e, 4 + i] = tha[i], thb[i]
        for c in range(12):
            Bl[e, 0, c] = B[e, 0, c]
            for i in range(3):
                sa = sb = 0.0
                for k in range(3):
                    sa += Jia[i, k] * B[e, 1 + k, c]
                    sb += Jib[i, k] * B[e, 4 + k, c]
                Bl[e, 1 + i, c], Bl[e, 4 + i, c] = sa, sb
    return 0


KERNELS = (beam_von_mises_kernel, tet_von_mises_kernel, beam_kinematics_kernel)

if __name__ == "__main__":   # make venv: compile (or load) every kernel into the cache
    from mm_dynamics.kernels import print_cache_report

    print_cache_report(KERNELS)
