"""Compiled kernels of the object model (numba; the cache and rules of ``mm_dynamics.kernels``: explicit
signatures, ``cache=True``, no fastmath).  The element modules document the formulas; these are their only
implementation."""

from __future__ import annotations

import math

from mm_dynamics.kernels import _OPTS, _f8_1, _f8_2, _i8_1  # sets NUMBA_CACHE_DIR before numba is imported

from .so3 import (TET_DET_SPATIAL, _cof_det, _exp_so3, _jinv_coeffs, _jl_inv, _log_so3, _polar_rotation,  # noqa: E402
                  _rotate_left, so3_exp_kernel)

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


_f8_3 = numba.float64[:, :, ::1]


@numba.njit(**_OPTS)
def _beam_element_kinematics(e, x, R, seg, y0, frames0, lengths0, Ma, Mb, V, M3, SC, p, Om, B, Bl):
    """Co-rotational kinematics of beam element e into V (10, 3), M3 (5, 3, 3), SC (7,), p (7,), Om (3, 12),
    B, Bl (7, 12); False for a zero or non-finite current length.

    Chord d = x_b − x_a, l = ‖d‖, r₁ = d/l; q = ½(R_a + R_b) y₀ (reference local y carried by the nodes),
    r₃ = r₁ × q/‖·‖, r₂ = r₃ × r₁, R_r = [r₁ r₂ r₃]; nodal section triads T_i = R_i F₀ and local rotations
    θ̄_i = log(R_rᵀ T_i); the frame spin's local rows Ω (3 × 12), B (7 × 12) mapping world DOF increments to
    [δl, δθ̄_a (spins), δθ̄_b], and B_l with the inverse left Jacobians applied; p = [l − l₀, θ̄_a, θ̄_b].
    V = [x_a, x_b, r₁, r₂, r₃, q_a, q_b, q, θ̄_a, θ̄_b]; M3 = [R_r, T_a, T_b, T_s⁻¹(θ̄_a), T_s⁻¹(θ̄_b)];
    SC = [l, q₁, q₂, c_a, c_b, c'_a/t, c'_b/t]."""
    ia, ib = seg[e, 0], seg[e, 1]
    for i in range(3):
        V[0, i], V[1, i] = x[ia, i], x[ib, i]
    d0, d1, d2 = V[1, 0] - V[0, 0], V[1, 1] - V[0, 1], V[1, 2] - V[0, 2]
    l = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if not (l > 0.0 and l < math.inf):
        return False
    V[2, 0], V[2, 1], V[2, 2] = d0 / l, d1 / l, d2 / l
    for i in range(3):
        sa = sb = 0.0
        for j in range(3):
            sa += R[ia, i, j] * y0[e, j]
            sb += R[ib, i, j] * y0[e, j]
        V[5, i], V[6, i] = sa, sb
        V[7, i] = 0.5 * (sa + sb)
    V[4, 0] = V[2, 1] * V[7, 2] - V[2, 2] * V[7, 1]
    V[4, 1] = V[2, 2] * V[7, 0] - V[2, 0] * V[7, 2]
    V[4, 2] = V[2, 0] * V[7, 1] - V[2, 1] * V[7, 0]
    n3 = math.sqrt(V[4, 0] * V[4, 0] + V[4, 1] * V[4, 1] + V[4, 2] * V[4, 2])
    V[4, 0], V[4, 1], V[4, 2] = V[4, 0] / n3, V[4, 1] / n3, V[4, 2] / n3
    V[3, 0] = V[4, 1] * V[2, 2] - V[4, 2] * V[2, 1]
    V[3, 1] = V[4, 2] * V[2, 0] - V[4, 0] * V[2, 2]
    V[3, 2] = V[4, 0] * V[2, 1] - V[4, 1] * V[2, 0]
    for i in range(3):
        M3[0, i, 0], M3[0, i, 1], M3[0, i, 2] = V[2, i], V[3, i], V[4, i]
    for i in range(3):
        for j in range(3):
            sa = sb = 0.0
            for k in range(3):
                sa += R[ia, i, k] * frames0[e, k, j]
                sb += R[ib, i, k] * frames0[e, k, j]
            M3[1, i, j], M3[2, i, j] = sa, sb
    for i in range(3):
        for j in range(3):
            sa = sb = 0.0
            for k in range(3):
                sa += M3[0, k, i] * M3[1, k, j]
                sb += M3[0, k, i] * M3[2, k, j]
            Ma[i, j], Mb[i, j] = sa, sb
    _log_so3(Ma, V, 8)
    _log_so3(Mb, V, 9)
    q1 = V[2, 0] * V[7, 0] + V[2, 1] * V[7, 1] + V[2, 2] * V[7, 2]
    q2 = V[3, 0] * V[7, 0] + V[3, 1] * V[7, 1] + V[3, 2] * V[7, 2]
    il = 1.0 / l
    Om[:, :] = 0.0
    for i in range(3):
        Om[1, i] = V[4, i] * il
        Om[1, 6 + i] = -V[4, i] * il
        Om[2, i] = -V[3, i] * il
        Om[2, 6 + i] = V[3, i] * il
    ratio = q1 / q2
    for c in range(12):
        Om[0, c] = ratio * Om[1, c]
    h2 = 2.0 * q2
    Om[0, 3] += (V[5, 1] * V[4, 2] - V[5, 2] * V[4, 1]) / h2
    Om[0, 4] += (V[5, 2] * V[4, 0] - V[5, 0] * V[4, 2]) / h2
    Om[0, 5] += (V[5, 0] * V[4, 1] - V[5, 1] * V[4, 0]) / h2
    Om[0, 9] += (V[6, 1] * V[4, 2] - V[6, 2] * V[4, 1]) / h2
    Om[0, 10] += (V[6, 2] * V[4, 0] - V[6, 0] * V[4, 2]) / h2
    Om[0, 11] += (V[6, 0] * V[4, 1] - V[6, 1] * V[4, 0]) / h2
    B[:, :] = 0.0
    for i in range(3):
        B[0, i] = -V[2, i]
        B[0, 6 + i] = V[2, i]
        for j in range(3):
            B[1 + i, 3 + j] = M3[0, j, i]
            B[4 + i, 9 + j] = M3[0, j, i]
    for i in range(3):
        for c in range(12):
            B[1 + i, c] -= Om[i, c]
            B[4 + i, c] -= Om[i, c]
    ta = math.sqrt(V[8, 0] * V[8, 0] + V[8, 1] * V[8, 1] + V[8, 2] * V[8, 2])
    tb = math.sqrt(V[9, 0] * V[9, 0] + V[9, 1] * V[9, 1] + V[9, 2] * V[9, 2])
    ca, dca = _jinv_coeffs(ta)
    cb, dcb = _jinv_coeffs(tb)
    _jl_inv(V, 8, ca, M3, 3)
    _jl_inv(V, 9, cb, M3, 4)
    SC[0], SC[1], SC[2], SC[3], SC[4], SC[5], SC[6] = l, q1, q2, ca, cb, dca, dcb
    p[0] = l - lengths0[e]
    for i in range(3):
        p[1 + i], p[4 + i] = V[8, i], V[9, i]
    for c in range(12):
        Bl[0, c] = B[0, c]
        for i in range(3):
            sa = sb = 0.0
            for k in range(3):
                sa += M3[3, i, k] * B[1 + k, c]
                sb += M3[4, i, k] * B[4 + k, c]
            Bl[1 + i, c], Bl[4 + i, c] = sa, sb
    return True


@numba.njit(numba.int64(_f8_2, _f8_3, numba.int64[:, ::1], _f8_2, _f8_3, _f8_1, _f8_2), **_OPTS)
def beam_deformations_kernel(x, R, seg, y0, frames0, lengths0, p):
    """Local deformational displacements p (E, 7) = [l − l₀ [m], θ̄_a, θ̄_b [rad]] of every beam element at nodal
    positions x (N, 3) [m] and orientations R (N, 3, 3), world axes (Battini & Pacoste 2002; the co-rotational
    kinematics of :func:`_beam_element_kinematics`: chord frame R_r = [r₁ r₂ r₃] with r₁ along the chord and r₃ ⟂
    the mean of the nodes' reference-y directions, θ̄_i = log(R_rᵀ R_i E₀)).  Returns 0, or e + 1 for the first
    element of zero or non-finite current length."""
    Ma, Mb = np.empty((3, 3)), np.empty((3, 3))
    V, M3, SC = np.empty((10, 3)), np.empty((5, 3, 3)), np.empty(7)
    Om, B, Bl = np.empty((3, 12)), np.empty((7, 12)), np.empty((7, 12))
    for e in range(seg.shape[0]):
        if not _beam_element_kinematics(e, x, R, seg, y0, frames0, lengths0, Ma, Mb, V, M3, SC, p[e], Om, B, Bl):
            return e + 1
    return 0


@numba.njit(**_OPTS)
def _matvec(A, x, out):
    """out = A x (dense, small)."""
    for r in range(A.shape[0]):
        acc = 0.0
        for k in range(A.shape[1]):
            acc += A[r, k] * x[k]
        out[r] = acc


@numba.njit(**_OPTS)
def _matvec_t(A, x, out):
    """out = Aᵀ x (dense, small)."""
    for c in range(A.shape[1]):
        acc = 0.0
        for k in range(A.shape[0]):
            acc += A[k, c] * x[k]
        out[c] = acc


@numba.njit(**_OPTS)
def _matmul(A, B, out):
    """out = A B (dense, small)."""
    for r in range(A.shape[0]):
        for c in range(B.shape[1]):
            acc = 0.0
            for k in range(A.shape[1]):
                acc += A[r, k] * B[k, c]
            out[r, c] = acc


@numba.njit(**_OPTS)
def _matmul_tn(A, B, out):
    """out = Aᵀ B (dense, small)."""
    for r in range(A.shape[1]):
        for c in range(B.shape[1]):
            acc = 0.0
            for k in range(A.shape[0]):
                acc += A[k, r] * B[k, c]
            out[r, c] = acc


@numba.njit(**_OPTS)
def _cross_cols(a, A, out):
    """out (3, k) = a × each column of A (3, k)."""
    for c in range(A.shape[1]):
        A0, A1, A2 = A[0, c], A[1, c], A[2, c]
        out[0, c] = a[1] * A2 - a[2] * A1
        out[1, c] = a[2] * A0 - a[0] * A2
        out[2, c] = a[0] * A1 - a[1] * A0


@numba.njit(**_OPTS)
def _dh_dtheta(th, m, c, dc, H):
    """H (3, 3) = ∂(T_s⁻ᵀ(θ) m)/∂θ at fixed m (Battini & Pacoste 2002, K_h):
    −½ S(m) + c (θ·m I + θ mᵀ − 2 m θᵀ) + (c'/t) (θ (θ·m) − |θ|² m) θᵀ."""
    tm = th[0] * m[0] + th[1] * m[1] + th[2] * m[2]
    tt = th[0] * th[0] + th[1] * th[1] + th[2] * th[2]
    for i in range(3):
        ttm = th[i] * tm - tt * m[i]
        for j in range(3):
            H[i, j] = c * (th[i] * m[j] - 2.0 * m[i] * th[j]) + dc * ttm * th[j]
        H[i, i] += c * tm
    H[0, 1] += 0.5 * m[2]
    H[1, 0] -= 0.5 * m[2]
    H[0, 2] -= 0.5 * m[1]
    H[2, 0] += 0.5 * m[1]
    H[1, 2] += 0.5 * m[0]
    H[2, 1] -= 0.5 * m[0]


@numba.njit(**_OPTS)
def _beam_geometric_tangent(V, M3, SC, B, Om, fl, K):
    """K (12, 12) += Bᵀ K_h B + K_m: the derivative of f_g = Bᵀ B_aᵀ f_l through B_a (T_s⁻ᵀ) and B at fixed
    f_l (``elements.beam``, consistent tangent).  K_m: variation of B at fixed (N, m_a, m_b) with
    f_u2 = N r₁ + [r₁ × M_w + (M₁ q₁/q₂) r₃]/l, f_u1 = −f_u2, f_wi = R_r m_i − (M₁/(2 q₂)) q_i × r₃,
    M_w = R_r (m_a + m_b), M₁ = r₁·M_w."""
    xa, xb, r1, r2, r3, qa, qb, q, tha, thb = V[0], V[1], V[2], V[3], V[4], V[5], V[6], V[7], V[8], V[9]
    Rr, Jia, Jib = M3[0], M3[3], M3[4]
    l, q1, q2, ca, cb, dca, dcb = SC[0], SC[1], SC[2], SC[3], SC[4], SC[5], SC[6]
    N = fl[0]
    ma, mb = np.empty(3), np.empty(3)
    for i in range(3):
        ma[i] = Jia[0, i] * fl[1] + Jia[1, i] * fl[2] + Jia[2, i] * fl[3]
        mb[i] = Jib[0, i] * fl[4] + Jib[1, i] * fl[5] + Jib[2, i] * fl[6]
    # K_h pulled back with B: Bᵀ Kh B, Kh blocks (1:4, 1:4) = H_a T_s⁻¹(θ̄_a), (4:7, 4:7) = H_b T_s⁻¹(θ̄_b)
    H, Kh = np.empty((3, 3)), np.zeros((7, 7))
    for blk in range(2):
        o = 1 + 3 * blk
        if blk == 0:
            _dh_dtheta(tha, fl[1:4], ca, dca, H)
            Ji = Jia
        else:
            _dh_dtheta(thb, fl[4:7], cb, dcb, H)
            Ji = Jib
        for i in range(3):
            for j in range(3):
                Kh[o + i, o + j] = H[i, 0] * Ji[0, j] + H[i, 1] * Ji[1, j] + H[i, 2] * Ji[2, j]
    KhB, BKB = np.empty((7, 12)), np.empty((12, 12))
    _matmul(Kh, B, KhB)                          # Kh's row and column 0 are zero
    _matmul_tn(B, KhB, BKB)
    for r in range(12):
        for c in range(12):
            K[r, c] += BKB[r, c]
    # K_m
    il = 1.0 / l
    Aw = np.empty((3, 12))
    for i in range(3):
        for c in range(12):
            Aw[i, c] = Rr[i, 0] * Om[0, c] + Rr[i, 1] * Om[1, c] + Rr[i, 2] * Om[2, c]
    A_r1 = np.zeros((3, 12))
    for i in range(3):
        for j in range(3):
            pij = ((1.0 if i == j else 0.0) - r1[i] * r1[j]) * il
            A_r1[i, j] = -pij
            A_r1[i, 6 + j] = pij
    A_qw = np.empty((3, 12))
    _cross_cols(q, Aw, A_qw)
    for o, qi in ((3, qa), (9, qb)):            # − ½ S(q_i) on the node's spin columns
        A_qw[0, o + 1] += 0.5 * qi[2]
        A_qw[0, o + 2] -= 0.5 * qi[1]
        A_qw[1, o + 0] -= 0.5 * qi[2]
        A_qw[1, o + 2] += 0.5 * qi[0]
        A_qw[2, o + 0] += 0.5 * qi[1]
        A_qw[2, o + 1] -= 0.5 * qi[0]
    A_q1, A_q2 = np.empty(12), np.empty(12)
    for c in range(12):
        A_q1[c] = r1[0] * A_qw[0, c] + r1[1] * A_qw[1, c] + r1[2] * A_qw[2, c]
        A_q2[c] = r2[0] * A_qw[0, c] + r2[1] * A_qw[1, c] + r2[2] * A_qw[2, c]
    Mv, Mw = np.empty(3), np.empty(3)
    for i in range(3):
        Mv[i] = ma[i] + mb[i]
    for i in range(3):
        Mw[i] = Rr[i, 0] * Mv[0] + Rr[i, 1] * Mv[1] + Rr[i, 2] * Mv[2]
    M1 = Mv[0]
    g = np.empty(3)
    g[0] = r1[1] * Mw[2] - r1[2] * Mw[1] + (M1 * q1 / q2) * r3[0]
    g[1] = r1[2] * Mw[0] - r1[0] * Mw[2] + (M1 * q1 / q2) * r3[1]
    g[2] = r1[0] * Mw[1] - r1[1] * Mw[0] + (M1 * q1 / q2) * r3[2]
    r3Aw, t1, t2, t3 = np.empty((3, 12)), np.empty((3, 12)), np.empty((3, 12)), np.empty((3, 12))
    _cross_cols(r3, Aw, r3Aw)
    _cross_cols(Mw, A_r1, t1)
    _cross_cols(Mw, Aw, t2)
    _cross_cols(r1, t2, t3)
    dfu2 = np.empty((3, 12))
    for i in range(3):
        for c in range(12):
            Ll = (-r1[c] if c < 3 else (r1[c - 6] if 6 <= c < 9 else 0.0))
            dfu2[i, c] = (N * A_r1[i, c] - (t1[i, c] + t3[i, c]) * il - g[i] * Ll * il * il
                          + (M1 / l) * r3[i] * (A_q1[c] / q2 - (q1 / (q2 * q2)) * A_q2[c])
                          - (M1 * q1 / (q2 * l)) * r3Aw[i, c])
    for i in range(3):
        for c in range(12):
            K[i, c] -= dfu2[i, c]
            K[6 + i, c] += dfu2[i, c]
    half = M1 / (2.0 * q2)
    Rm, qxr3 = np.empty(3), np.empty(3)
    for o, qi, mi in ((3, qa, ma), (9, qb, mb)):
        for i in range(3):
            Rm[i] = Rr[i, 0] * mi[0] + Rr[i, 1] * mi[1] + Rr[i, 2] * mi[2]
        qxr3[0] = qi[1] * r3[2] - qi[2] * r3[1]
        qxr3[1] = qi[2] * r3[0] - qi[0] * r3[2]
        qxr3[2] = qi[0] * r3[1] - qi[1] * r3[0]
        _cross_cols(Rm, Aw, t1)
        _cross_cols(qi, r3Aw, t2)
        for i in range(3):
            for c in range(12):
                K[o + i, c] += (-t1[i, c] + (M1 / (2.0 * q2 * q2)) * qxr3[i] * A_q2[c] + half * t2[i, c])
        # r3 × (−q_i × δw_i): − half S(r3) S(q_i) = − half (q_i r3ᵀ − (r3·q_i) I) on the node's spin columns
        for i in range(3):
            for j in range(3):
                ss = qi[i] * r3[j] - (r3[0] * qi[0] + r3[1] * qi[1] + r3[2] * qi[2] if i == j else 0.0)
                K[o + i, o + j] -= half * ss


@numba.njit(numba.int64(_f8_2, _f8_3, _f8_2, _f8_2, numba.int64[:, ::1], _f8_2, _f8_3, _f8_1, _f8_3, _f8_1, _f8_2,
                        numba.float64, numba.float64, numba.int64, numba.int32[:, :, ::1],
                        _f8_1, _f8_1, _f8_1, _f8_1), **_OPTS)
def beam_forces_kernel(x, R, v, w, seg, y0, frames0, lengths0, K7, m_e, rot_diag_e, alpha, beta, level, scatter,
                       f_el, f_d, K_data, C_data):
    """Co-rotational elastic and damping forces of every beam element, assembled (``elements.beam`` documents the
    formulation), and with ``level`` ≥ 1 their tangents into the CSR data arrays of the group's pattern
    (``scatter`` (E, 12, 12): data position of each element-matrix entry).

    Per element, with the kinematics of :func:`_beam_element_kinematics`: f_l = K_l p, f_e = B_lᵀ f_l;
    damping on the co-rotated deformation rate, f_d = β B_lᵀ K_l (B_l v_e) + α Pᵀ M_e P v_e (P v_e: the nodal
    velocities minus the element's rigid field, mean node velocity + w_r × (x − x_c), w_r = R_r Ω v_e; M_e the
    translational consistent mass and the nodal rotary inertias T_i diag(J) T_iᵀ); level 1: K = B_lᵀ K_l B_l,
    level 2: + the geometric part (:func:`_beam_geometric_tangent`); C = β B_lᵀ K_l B_l + α Pᵀ M_e P.
    x, v, w (N, 3) [m, m/s, rad/s], R (N, 3, 3); f_el, f_d (6N,) [N, N m] overwritten; K_data, C_data
    overwritten when level ≥ 1.  Returns 0, or e + 1 for the first element of zero or non-finite current length."""
    E = seg.shape[0]
    f_el[:] = 0.0
    f_d[:] = 0.0
    if level > 0:
        K_data[:] = 0.0
        C_data[:] = 0.0
    Ma, Mb = np.empty((3, 3)), np.empty((3, 3))
    V, M3, SC, p = np.empty((10, 3)), np.empty((5, 3, 3)), np.empty(7), np.empty(7)
    Om, B, Bl = np.empty((3, 12)), np.empty((7, 12)), np.empty((7, 12))
    fl, fe, vg, bv, kbv = np.empty(7), np.empty(12), np.empty(12), np.empty(7), np.empty(7)
    Aw, Pv, y, Pi = np.empty((3, 12)), np.empty(12), np.empty(12), np.empty((12, 12))
    KB, Ke, Ce, Me = np.empty((7, 12)), np.empty((12, 12)), np.empty((12, 12)), np.empty((12, 12))
    P, MP = np.empty((12, 12)), np.empty((12, 12))
    wr, xc, rb = np.empty(3), np.empty(3), np.empty(3)
    for e in range(E):
        if not _beam_element_kinematics(e, x, R, seg, y0, frames0, lengths0, Ma, Mb, V, M3, SC, p, Om, B, Bl):
            return e + 1
        ia, ib = seg[e, 0], seg[e, 1]
        K7e = K7[e]
        _matvec(K7e, p, fl)
        _matvec_t(Bl, fl, fe)
        for i in range(3):
            vg[i], vg[3 + i], vg[6 + i], vg[9 + i] = v[ia, i], w[ia, i], v[ib, i], w[ib, i]
        for c in range(12):
            y[c] = 0.0
        if beta != 0.0:                           # β B_lᵀ K_l (B_l v_e)
            _matvec(Bl, vg, bv)
            _matvec(K7e, bv, kbv)
            for i in range(7):
                kbv[i] *= beta
            _matvec_t(Bl, kbv, y)
        me = m_e[e]
        if alpha != 0.0 or level > 0:
            Rr = M3[0]
            for i in range(3):
                for c in range(12):
                    Aw[i, c] = Rr[i, 0] * Om[0, c] + Rr[i, 1] * Om[1, c] + Rr[i, 2] * Om[2, c]
            for i in range(3):
                xc[i] = 0.5 * (V[0, i] + V[1, i])
            # element mass: translational consistent blocks m/3, m/6; rotary T_i diag(J) T_iᵀ
            Me[:, :] = 0.0
            for a in range(2):
                for b in range(2):
                    mab = me / 3.0 if a == b else me / 6.0
                    for i in range(3):
                        Me[6 * a + i, 6 * b + i] = mab
                T = M3[1 + a]
                for i in range(3):
                    for j in range(3):
                        acc = 0.0
                        for k in range(3):
                            acc += T[i, k] * rot_diag_e[e, k] * T[j, k]
                        Me[6 * a + 3 + i, 6 * a + 3 + j] = acc
        if alpha != 0.0:                          # α Pᵀ M_e P v_e
            for i in range(3):
                acc = 0.0
                for c in range(12):
                    acc += Aw[i, c] * vg[c]
                wr[i] = acc
            for a in range(2):
                o = 6 * a
                for i in range(3):
                    rb[i] = V[a, i] - xc[i]
                Pv[o + 0] = vg[o + 0] - 0.5 * (vg[0] + vg[6]) - (wr[1] * rb[2] - wr[2] * rb[1])
                Pv[o + 1] = vg[o + 1] - 0.5 * (vg[1] + vg[7]) - (wr[2] * rb[0] - wr[0] * rb[2])
                Pv[o + 2] = vg[o + 2] - 0.5 * (vg[2] + vg[8]) - (wr[0] * rb[1] - wr[1] * rb[0])
                for i in range(3):
                    Pv[o + 3 + i] = vg[o + 3 + i] - wr[i]
            for r in range(12):
                acc = 0.0
                for c in range(12):
                    acc += Me[r, c] * Pv[c]
                fe_r = alpha * acc
                Pi[0, r] = fe_r                   # scratch row: z = α M_e P v_e
            # Pᵀ z = z − Πᵀ z; Πᵀ z = ½(z_ta + z_tb) on both translations + Awᵀ Σ_i (r_i × z_ti + z_ri)
            for i in range(3):
                wr[i] = 0.0
            for a in range(2):
                o = 6 * a
                for i in range(3):
                    rb[i] = V[a, i] - xc[i]
                z0, z1, z2 = Pi[0, o], Pi[0, o + 1], Pi[0, o + 2]
                wr[0] += rb[1] * z2 - rb[2] * z1 + Pi[0, o + 3]
                wr[1] += rb[2] * z0 - rb[0] * z2 + Pi[0, o + 4]
                wr[2] += rb[0] * z1 - rb[1] * z0 + Pi[0, o + 5]
            for c in range(12):
                acc = Aw[0, c] * wr[0] + Aw[1, c] * wr[1] + Aw[2, c] * wr[2]
                if c < 3:
                    acc += 0.5 * (Pi[0, c] + Pi[0, 6 + c])
                elif 6 <= c < 9:
                    acc += 0.5 * (Pi[0, c - 6] + Pi[0, c])
                y[c] += Pi[0, c] - acc
        for c in range(12):
            dof = 6 * (ia if c < 6 else ib) + (c % 6)
            f_el[dof] += fe[c]
            f_d[dof] += y[c]
        if level == 0:
            continue
        # tangents: K_l B_l, material part B_lᵀ K_l B_l
        _matmul(K7e, Bl, KB)
        _matmul_tn(Bl, KB, Ke)
        for r in range(12):
            for c in range(12):
                Ce[r, c] = beta * Ke[r, c]
        if level == 2:
            _beam_geometric_tangent(V, M3, SC, B, Om, fl, Ke)
        if alpha != 0.0:                          # α Pᵀ M_e P, P = I − Π
            Pi[:, :] = 0.0
            for a in range(2):
                o = 6 * a
                for i in range(3):
                    rb[i] = V[a, i] - xc[i]
                for i in range(3):
                    Pi[o + i, i] += 0.5
                    Pi[o + i, 6 + i] += 0.5
                for c in range(12):
                    Pi[o + 0, c] -= rb[1] * Aw[2, c] - rb[2] * Aw[1, c]
                    Pi[o + 1, c] -= rb[2] * Aw[0, c] - rb[0] * Aw[2, c]
                    Pi[o + 2, c] -= rb[0] * Aw[1, c] - rb[1] * Aw[0, c]
                    for i in range(3):
                        Pi[o + 3 + i, c] = Aw[i, c]
            for r in range(12):
                for c in range(12):
                    P[r, c] = (1.0 if r == c else 0.0) - Pi[r, c]
            _matmul(Me, P, MP)
            _matmul_tn(P, MP, Pi)                 # Pᵀ M_e P (Π no longer needed)
            for r in range(12):
                for c in range(12):
                    Ce[r, c] += alpha * Pi[r, c]
        sc = scatter[e]
        for r in range(12):
            for c in range(12):
                K_data[sc[r, c]] += Ke[r, c]
                C_data[sc[r, c]] += Ce[r, c]
    return 0


# ----------------------------------------------------------------------------------------------------------------
# Co-rotational tetrahedra (``elements.tet`` documents the formulation)
# ----------------------------------------------------------------------------------------------------------------

@numba.njit(inline="always", **_OPTS)
def _tet_gradient(xs, tets, G, e, F):
    """F (3, 3) = Σ_a (x_a − x_0) ⊗ g_a (a = 1..3) of element e: the deformation gradient (or its rate for
    velocities xs), from edge vectors so a large common offset costs no precision."""
    n0 = tets[e, 0]
    for i in range(3):
        for j in range(3):
            F[i, j] = 0.0
    for a in range(1, 4):
        na = tets[e, a]
        for i in range(3):
            dx = xs[na, i] - xs[n0, i]
            for j in range(3):
                F[i, j] += dx * G[e, a, j]


@numba.njit(numba.int64(_f8_2, _f8_2, numba.int64[:, ::1], _f8_3, _f8_1, numba.float64, numba.float64, _f8_1,
                        numba.float64, numba.float64, numba.int64, numba.int32[:, :, ::1], _f8_1, _f8_1, _f8_1,
                        _f8_1), **_OPTS)
def tet_forces_kernel(x, v, tets, G, vol, lam, mu, c_damp, alpha, beta, level, scatter, f_el, f_d, K_data, C_data):
    """Co-rotational elastic and damping forces of every tetrahedron, assembled, and with ``level`` ≥ 1 their
    tangents into the CSR data arrays of the group's pattern (``scatter`` (E, 12, 12)).

    Per element (nodes tets[e], shape gradients G[e] (4, 3) [1/m], volume V): F, polar R (:func:`_polar_rotation`),
    V R σ = 2μV F + (λV(tr S − 3) − 2μV) R (S = RᵀF symmetric), f_a = (V R σ) g_a.  Damping on the deformation
    rate: β part τ = β(λ tr d I + 2μ d), d = sym(Ḟ F⁻¹), f_a += V τ n_a with n_a = F⁻ᵀ g_a (R g_a for
    det F < 0.05); α part f_a += αc (v_a − v̄ − ω × r_a), r_a = x_a − x̄, ω = J⁻¹ Σ r_a × (v_a − v̄),
    J = tr(Θ) I − Θ, Θ = Σ r_a r_aᵀ (c = ``c_damp``).  Tangents: K_ab = V[λ h_a h_bᵀ + μ h_b h_aᵀ + μ (g_a·g_b) I],
    h_a = R g_a; C_ab = βV[λ n_a n_bᵀ + μ n_b n_aᵀ + μ (n_a·n_b) I] + αc[(δ_ab − ¼) I + [r_a]× J⁻¹ [r_b]×].
    x, v (N, 3) [m, m/s]; f_el, f_d (3N,) [N] overwritten; K_data, C_data overwritten when level ≥ 1.
    Returns 0, or e + 1 for the first element whose forces are not finite."""
    E = tets.shape[0]
    f_el[:] = 0.0
    f_d[:] = 0.0
    if level > 0:
        K_data[:] = 0.0
        C_data[:] = 0.0
    M9 = np.empty((12, 3, 3))                                  # 3 × 3 scratch
    F, Fd, cofF, X, C, R = M9[0], M9[1], M9[2], M9[3], M9[4], M9[5]
    P, Pd, Ninv, L, Th, Ji = M9[6], M9[7], M9[8], M9[9], M9[10], M9[11]
    V4 = np.empty((5, 4, 3))
    g4, h4, n4, r4, u4 = V4[0], V4[1], V4[2], V4[3], V4[4]
    xb, vb, mv, om = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    Ke, Ce, A3, B3 = np.empty((12, 12)), np.empty((12, 12)), np.empty((3, 3)), np.empty((3, 3))
    damp = alpha != 0.0 or beta != 0.0
    for e in range(E):
        V = vol[e]
        for j in range(3):
            acc = 0.0
            for a in range(1, 4):
                g4[a, j] = G[e, a, j]
                acc += G[e, a, j]
            g4[0, j] = -acc
        _tet_gradient(x, tets, G, e, F)
        detF = _cof_det(F, cofF)
        _polar_rotation(F, cofF, detF, X, C, R)
        trS = 0.0
        for i in range(3):
            for j in range(3):
                trS += R[i, j] * F[i, j]
        coef = lam * V * (trS - 3.0) - 2.0 * mu * V
        for i in range(3):
            for j in range(3):
                P[i, j] = 2.0 * mu * V * F[i, j] + coef * R[i, j]
                Pd[i, j] = 0.0
        if damp or level > 0:
            if detF >= TET_DET_SPATIAL:
                for i in range(3):
                    for j in range(3):
                        Ninv[i, j] = cofF[i, j] / detF          # F⁻ᵀ
            else:
                for i in range(3):
                    for j in range(3):
                        Ninv[i, j] = R[i, j]
        if beta != 0.0 and damp:
            _tet_gradient(v, tets, G, e, Fd)
            for i in range(3):                                  # L = Ḟ F⁻¹
                for j in range(3):
                    L[i, j] = Fd[i, 0] * Ninv[j, 0] + Fd[i, 1] * Ninv[j, 1] + Fd[i, 2] * Ninv[j, 2]
            trd = L[0, 0] + L[1, 1] + L[2, 2]
            for i in range(3):
                for j in range(3):
                    A3[i, j] = (beta * mu * V) * (L[i, j] + L[j, i])   # 2βμV sym(L)
                A3[i, i] += beta * lam * V * trd
            for i in range(3):                                  # τV F⁻ᵀ
                for j in range(3):
                    Pd[i, j] = A3[i, 0] * Ninv[0, j] + A3[i, 1] * Ninv[1, j] + A3[i, 2] * Ninv[2, j]
        if alpha != 0.0 or (level > 0 and damp):
            for i in range(3):
                sx = sv = 0.0
                for a in range(4):
                    sx += x[tets[e, a], i]
                    sv += v[tets[e, a], i]
                xb[i], vb[i] = 0.25 * sx, 0.25 * sv
            for a in range(4):
                for i in range(3):
                    r4[a, i] = x[tets[e, a], i] - xb[i]
                    u4[a, i] = v[tets[e, a], i] - vb[i]
            for i in range(3):
                for j in range(3):
                    acc = 0.0
                    for a in range(4):
                        acc += r4[a, i] * r4[a, j]
                    Th[i, j] = -acc
            tr = -(Th[0, 0] + Th[1, 1] + Th[2, 2])
            for i in range(3):
                Th[i, i] += tr                                  # J = tr(Θ) I − Θ
            dJ = _cof_det(Th, Ji)
            for i in range(3):
                for j in range(3):
                    Ji[i, j] = Ji[i, j] / dJ                   # J symmetric: J⁻¹ = cof(J)ᵀ/det = cof(J)/det
        fac = alpha * c_damp[e]
        if alpha != 0.0:
            mv[:] = 0.0
            for a in range(4):
                mv[0] += r4[a, 1] * u4[a, 2] - r4[a, 2] * u4[a, 1]
                mv[1] += r4[a, 2] * u4[a, 0] - r4[a, 0] * u4[a, 2]
                mv[2] += r4[a, 0] * u4[a, 1] - r4[a, 1] * u4[a, 0]
            for i in range(3):
                om[i] = Ji[i, 0] * mv[0] + Ji[i, 1] * mv[1] + Ji[i, 2] * mv[2]
        for a in range(4):
            dof = 3 * tets[e, a]
            for i in range(3):
                f_el[dof + i] += P[i, 0] * g4[a, 0] + P[i, 1] * g4[a, 1] + P[i, 2] * g4[a, 2]
            if damp:
                for i in range(3):
                    fd = Pd[i, 0] * g4[a, 0] + Pd[i, 1] * g4[a, 1] + Pd[i, 2] * g4[a, 2]
                    if alpha != 0.0:
                        i1, i2 = (i + 1) % 3, (i + 2) % 3
                        fd += fac * (u4[a, i] - (om[i1] * r4[a, i2] - om[i2] * r4[a, i1]))
                    f_d[dof + i] += fd
        if level == 0:
            continue
        for a in range(4):
            for i in range(3):
                h4[a, i] = R[i, 0] * g4[a, 0] + R[i, 1] * g4[a, 1] + R[i, 2] * g4[a, 2]
                n4[a, i] = Ninv[i, 0] * g4[a, 0] + Ninv[i, 1] * g4[a, 1] + Ninv[i, 2] * g4[a, 2]
        for a in range(4):
            for b in range(4):
                gg = g4[a, 0] * g4[b, 0] + g4[a, 1] * g4[b, 1] + g4[a, 2] * g4[b, 2]
                nn = n4[a, 0] * n4[b, 0] + n4[a, 1] * n4[b, 1] + n4[a, 2] * n4[b, 2]
                if alpha != 0.0:                                # [r_a]× J⁻¹ [r_b]×
                    for i in range(3):
                        for j in range(3):
                            acc = 0.0                           # (J⁻¹ [r_b]×)_ij = J⁻¹_i· (e_j × r_b)
                            for k in range(3):
                                k1, k2 = (k + 1) % 3, (k + 2) % 3
                                sk = (r4[b, k1] if j == k2 else 0.0) - (r4[b, k2] if j == k1 else 0.0)
                                acc += Ji[i, k] * sk
                            A3[i, j] = acc
                    for i in range(3):
                        i1, i2 = (i + 1) % 3, (i + 2) % 3
                        for j in range(3):
                            B3[i, j] = r4[a, i1] * A3[i2, j] - r4[a, i2] * A3[i1, j]
                for i in range(3):
                    for j in range(3):
                        k = V * (lam * h4[a, i] * h4[b, j] + mu * h4[b, i] * h4[a, j])
                        c = beta * V * (lam * n4[a, i] * n4[b, j] + mu * n4[b, i] * n4[a, j])
                        if i == j:
                            k += V * mu * gg
                            c += beta * V * mu * nn
                            if alpha != 0.0:
                                c += fac * ((1.0 if a == b else 0.0) - 0.25)
                        if alpha != 0.0:
                            c += fac * B3[i, j]
                        Ke[3 * a + i, 3 * b + j] = k
                        Ce[3 * a + i, 3 * b + j] = c
        sc = scatter[e]
        for r in range(12):
            for c in range(12):
                K_data[sc[r, c]] += Ke[r, c]
                C_data[sc[r, c]] += Ce[r, c]
    return 0


@numba.njit(numba.float64(_f8_2, numba.int64[:, ::1], _f8_3, _f8_1, numba.float64, numba.float64, _f8_2, _f8_1,
                          _f8_3), **_OPTS)
def tet_stress_kernel(x, tets, G, vol, lam, mu, sig, det, R_out):
    """Co-rotated stress of every tetrahedron at positions x (N, 3) [m]: sig (E, 6) = [σ_xx, σ_yy, σ_zz, σ_xy, σ_yz,
    σ_xz] [Pa] of σ = λ tr(ε) I + 2μ ε in the element frame, ε = sym(RᵀF) − I (polar R); det (E,) = det F;
    R_out (E, 3, 3) the element rotations (when it has E rows).  Returns the strain energy
    Σ V (μ ε:ε + ½ λ tr(ε)²) [J]."""
    M9 = np.empty((6, 3, 3))
    F, cofF, X, C, R, S = M9[0], M9[1], M9[2], M9[3], M9[4], M9[5]
    W = 0.0
    for e in range(tets.shape[0]):
        _tet_gradient(x, tets, G, e, F)
        detF = _cof_det(F, cofF)
        det[e] = detF
        _polar_rotation(F, cofF, detF, X, C, R)
        if R_out.shape[0] > 0:
            for i in range(3):
                for j in range(3):
                    R_out[e, i, j] = R[i, j]
        for i in range(3):
            for j in range(3):
                S[i, j] = R[0, i] * F[0, j] + R[1, i] * F[1, j] + R[2, i] * F[2, j]
        e00, e11, e22 = S[0, 0] - 1.0, S[1, 1] - 1.0, S[2, 2] - 1.0
        e01, e12, e02 = 0.5 * (S[0, 1] + S[1, 0]), 0.5 * (S[1, 2] + S[2, 1]), 0.5 * (S[0, 2] + S[2, 0])
        tr = e00 + e11 + e22
        sig[e, 0] = lam * tr + 2.0 * mu * e00
        sig[e, 1] = lam * tr + 2.0 * mu * e11
        sig[e, 2] = lam * tr + 2.0 * mu * e22
        sig[e, 3] = 2.0 * mu * e01
        sig[e, 4] = 2.0 * mu * e12
        sig[e, 5] = 2.0 * mu * e02
        W += vol[e] * (mu * (e00 * e00 + e11 * e11 + e22 * e22 + 2.0 * (e01 * e01 + e12 * e12 + e02 * e02))
                       + 0.5 * lam * tr * tr)
    return W


# ----------------------------------------------------------------------------------------------------------------
# SO(3) and the generalized-α integrator's node loops (``dynamics.GeneralizedAlpha``)
# ----------------------------------------------------------------------------------------------------------------

@numba.njit(numba.void(_f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2, _f8_1, numba.float64, numba.float64,
                       numba.float64, _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2), **_OPTS)
def newmark_update_kernel(x0, R0, v0, a0, w0, al0, a_vec, h, gamma, beta, x1, R1, v1, a1, w1, al1):
    """Newmark updates of node i from the packed accelerations a_vec (N d,) at t + h (d = 3 or 6 DOFs per node):
    x₁ = x₀ + h v₀ + h²((½ − β) a₀ + β a₁), v₁ = v₀ + h((1 − γ) a₀ + γ a₁); for d = 6 the spatial rotation form
    Δθ = h ω₀ + h²((½ − β) α₀ + β α₁), R₁ = exp(S(Δθ)) R₀, ω₁ = ω₀ + h((1 − γ) α₀ + γ α₁).  Units SI, world
    axes; the rotation arrays are empty for d = 3."""
    N = x0.shape[0]
    d = a_vec.size // N
    E = np.empty((3, 3))
    th = np.empty(3)
    for i in range(N):
        o = d * i
        for k in range(3):
            a = a_vec[o + k]
            a1[i, k] = a
            x1[i, k] = x0[i, k] + h * v0[i, k] + h * h * ((0.5 - beta) * a0[i, k] + beta * a)
            v1[i, k] = v0[i, k] + h * ((1.0 - gamma) * a0[i, k] + gamma * a)
        if d == 6:
            for k in range(3):
                al = a_vec[o + 3 + k]
                al1[i, k] = al
                th[k] = h * w0[i, k] + h * h * ((0.5 - beta) * al0[i, k] + beta * al)
                w1[i, k] = w0[i, k] + h * ((1.0 - gamma) * al0[i, k] + gamma * al)
            _exp_so3(th[0], th[1], th[2], E)
            _rotate_left(E, R0[i], R1[i])


@numba.njit(numba.void(_i8_1, _i8_1, _f8_2, _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2,
                       _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2, _f8_1), **_OPTS)
def apply_grasps_kernel(nodes, grasp, r0, P, Rg, V, W, A, AL, x, R, v, w, a, al, a_vec):
    """Grasped nodes follow their grasp frame rigidly: node j of grasp k (nodes[j], grasp[j] = k) at reference
    offset r0[j] from the grasp point gets r = R_g r0, x = p + r, v = v_g + ω × r, a = a_g + α × r + ω × (ω × r)
    and, with 6-DOF nodes, R = R_g, ω, α of the frame; its packed accelerations in a_vec are set to match.
    Frames: P, V, W, A, AL (m, 3) [m, m/s, rad/s, m/s², rad/s²], Rg (m, 3, 3), world axes."""
    N = x.shape[0]
    d = a_vec.size // N
    r = np.empty(3)
    wr = np.empty(3)
    for j in range(nodes.size):
        n, k = nodes[j], grasp[j]
        for i in range(3):
            r[i] = Rg[k, i, 0] * r0[j, 0] + Rg[k, i, 1] * r0[j, 1] + Rg[k, i, 2] * r0[j, 2]
        om, alk = W[k], AL[k]
        wr[0] = om[1] * r[2] - om[2] * r[1]
        wr[1] = om[2] * r[0] - om[0] * r[2]
        wr[2] = om[0] * r[1] - om[1] * r[0]
        a[n, 0] = A[k, 0] + (alk[1] * r[2] - alk[2] * r[1]) + (om[1] * wr[2] - om[2] * wr[1])
        a[n, 1] = A[k, 1] + (alk[2] * r[0] - alk[0] * r[2]) + (om[2] * wr[0] - om[0] * wr[2])
        a[n, 2] = A[k, 2] + (alk[0] * r[1] - alk[1] * r[0]) + (om[0] * wr[1] - om[1] * wr[0])
        for i in range(3):
            x[n, i] = P[k, i] + r[i]
            v[n, i] = V[k, i] + wr[i]
            a_vec[d * n + i] = a[n, i]
        if d == 6:
            for i in range(3):
                w[n, i] = om[i]
                al[n, i] = alk[i]
                a_vec[d * n + 3 + i] = alk[i]
                for c in range(3):
                    R[n, i, c] = Rg[k, i, c]


@numba.njit(numba.void(_f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2, _f8_1, numba.float64, numba.float64,
                       numba.float64, _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2, _i8_1, _i8_1, _f8_2, _f8_2, _f8_3,
                       _f8_2, _f8_2, _f8_2, _f8_2), **_OPTS)
def ga_predict_kernel(x0, R0, v0, a0, w0, al0, a_vec, h, gamma, beta, x1, R1, v1, a1, w1, al1, nodes, grasp, r0,
                      P, Rg, V, W, A, AL):
    """The state of one Newton iterate: :func:`newmark_update_kernel` from a_vec, then the grasped nodes on their
    frames (:func:`apply_grasps_kernel`, which also sets their entries of a_vec)."""
    newmark_update_kernel(x0, R0, v0, a0, w0, al0, a_vec, h, gamma, beta, x1, R1, v1, a1, w1, al1)
    apply_grasps_kernel(nodes, grasp, r0, P, Rg, V, W, A, AL, x1, R1, v1, w1, a1, al1, a_vec)


@numba.njit(numba.void(numba.int32[::1], numba.int32[::1], _f8_1, _f8_1, _f8_3, _f8_3, _f8_2, _f8_2, _f8_1),
            **_OPTS)
def inertia_kernel(indptr, indices, m_node, a_vec, R, J_body, w, al, out):
    """out = M a (+ J_w α + ω × J_w ω on the rotational DOFs of 6-DOF nodes, J_w = R J_body Rᵀ) [N, N m]:
    the inertia forces of the object at packed accelerations a_vec (N d,).  The translational mass is
    m_node ⊗ I₃ (both element types): m_node is the N × N nodal mass matrix in CSR (indptr, indices, data)."""
    Nn = indptr.size - 1
    d = a_vec.size // Nn
    for i in range(Nn):
        a0 = a1 = a2 = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            mij, o = m_node[p], d * indices[p]
            a0 += mij * a_vec[o]
            a1 += mij * a_vec[o + 1]
            a2 += mij * a_vec[o + 2]
        out[d * i], out[d * i + 1], out[d * i + 2] = a0, a1, a2
    N = w.shape[0]
    if N == 0:
        return
    Jw = np.empty((3, 3))
    RJ = np.empty((3, 3))
    for i in range(N):
        Ri, Ji = R[i], J_body[i]
        for r in range(3):
            for c in range(3):
                RJ[r, c] = Ri[r, 0] * Ji[0, c] + Ri[r, 1] * Ji[1, c] + Ri[r, 2] * Ji[2, c]
        for r in range(3):
            for c in range(3):
                Jw[r, c] = RJ[r, 0] * Ri[c, 0] + RJ[r, 1] * Ri[c, 1] + RJ[r, 2] * Ri[c, 2]
        w0, w1, w2 = w[i, 0], w[i, 1], w[i, 2]
        h0 = Jw[0, 0] * w0 + Jw[0, 1] * w1 + Jw[0, 2] * w2
        h1 = Jw[1, 0] * w0 + Jw[1, 1] * w1 + Jw[1, 2] * w2
        h2 = Jw[2, 0] * w0 + Jw[2, 1] * w1 + Jw[2, 2] * w2
        o = 6 * i + 3
        out[o] = Jw[0, 0] * al[i, 0] + Jw[0, 1] * al[i, 1] + Jw[0, 2] * al[i, 2] + (w1 * h2 - w2 * h1)
        out[o + 1] = Jw[1, 0] * al[i, 0] + Jw[1, 1] * al[i, 1] + Jw[1, 2] * al[i, 2] + (w2 * h0 - w0 * h2)
        out[o + 2] = Jw[2, 0] * al[i, 0] + Jw[2, 1] * al[i, 1] + Jw[2, 2] * al[i, 2] + (w0 * h1 - w1 * h0)


@numba.njit(inline="always", **_OPTS)
def _ga_residual(inertia1, inertia0, f_el, f_d, f_ext, g0, alpha_m, alpha_f, free, g1, r):
    """Generalized-α residual r = (1 − α_m) I₁ + α_m I₀ + (1 − α_f) g₁ + α_f g₀ with g₁ = f_el + f_d − f_ext
    (into g1 and r, (ndof,) [N, N m]); returns max |r| over the free DOFs."""
    for i in range(r.size):
        g = f_el[i] + f_d[i] - f_ext[i]
        g1[i] = g
        r[i] = (1.0 - alpha_m) * inertia1[i] + alpha_m * inertia0[i] + (1.0 - alpha_f) * g + alpha_f * g0[i]
    res = 0.0
    for j in range(free.size):
        a = abs(r[free[j]])
        if a > res or a != a:
            res = a
    return res


@numba.njit(numba.float64(_f8_1, _f8_2, _i8_1, _i8_1, _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2), **_OPTS)
def grasp_wrench_kernel(r, x, nodes, offsets, P, Lam, a_g, force, wrench, rg):
    """Wrench of the residual r on each grasp's nodes (nodes[offsets[k]:offsets[k+1]]): wrench[k] = [Σ f; Σ (x − p_k)
    × f (+ Σ nodal moments for 6-DOF nodes)] (world axes, about the grasp point P[k]) — what the grasp exerts on
    the object.  With attached grasps (Lam (m, 6, 6) non-empty) also the grasp bodies' residual
    rg[k] = Λ_k ā_k − force_k + wrench_k; returns max |rg| (0 without)."""
    N = x.shape[0]
    d = r.size // N
    m = offsets.size - 1
    res = 0.0
    for k in range(m):
        for c in range(6):
            wrench[k, c] = 0.0
        for j in range(offsets[k], offsets[k + 1]):
            n = nodes[j]
            f0, f1, f2 = r[d * n], r[d * n + 1], r[d * n + 2]
            q0, q1, q2 = x[n, 0] - P[k, 0], x[n, 1] - P[k, 1], x[n, 2] - P[k, 2]
            wrench[k, 0] += f0
            wrench[k, 1] += f1
            wrench[k, 2] += f2
            wrench[k, 3] += q1 * f2 - q2 * f1
            wrench[k, 4] += q2 * f0 - q0 * f2
            wrench[k, 5] += q0 * f1 - q1 * f0
            if d == 6:
                wrench[k, 3] += r[d * n + 3]
                wrench[k, 4] += r[d * n + 4]
                wrench[k, 5] += r[d * n + 5]
        if Lam.shape[0] > 0:
            for i in range(6):
                acc = 0.0
                for c in range(6):
                    acc += Lam[k, i, c] * a_g[k, c]
                rg[k, i] = acc - force[k, i] + wrench[k, i]
                a = abs(rg[k, i])
                if a > res or a != a:
                    res = a
    return res


@numba.njit(numba.float64(numba.int32[::1], numba.int32[::1], _f8_1, _f8_1, _f8_3, _f8_3, _f8_2, _f8_2, _f8_1, _f8_1,
                          _f8_1, _f8_1, _f8_1, _f8_1, numba.float64, numba.float64, _i8_1, _f8_1, _f8_1, _f8_2, _i8_1,
                          _i8_1, _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2), **_OPTS)
def ga_residual_kernel(m_ptr, m_ind, m_node, a_vec, R, J_body, w, al, inertia1, inertia0, f_el, f_d, f_ext, g0,
                       alpha_m, alpha_f, free, g1, r, x, nodes, offsets, P, Lam, a_g, force, wrench, rg):
    """The Newton residual of one iteration: inertia1 = :func:`inertia_kernel`, r and g1 of :func:`_ga_residual`,
    and with grasps (offsets of m + 1 > 1 entries) the wrenches and grasp-body residuals of
    :func:`grasp_wrench_kernel`.  Returns the larger of max |r_free| and max |r_g| (NaN if either is NaN)."""
    inertia_kernel(m_ptr, m_ind, m_node, a_vec, R, J_body, w, al, inertia1)
    res = _ga_residual(inertia1, inertia0, f_el, f_d, f_ext, g0, alpha_m, alpha_f, free, g1, r)
    if offsets.size > 1:
        res_g = grasp_wrench_kernel(r, x, nodes, offsets, P, Lam, a_g, force, wrench, rg)
        if res_g > res or res_g != res_g:
            res = res_g
    return res


@numba.njit(numba.void(_f8_2, _f8_3, _f8_2, _f8_2, _f8_2, numba.float64, _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2),
            **_OPTS)
def frames_constant_acceleration_kernel(P0, Rg0, V0, W0, a_g, h, P, Rg, V, W, A, AL):
    """Grasp-frame motions at t + h for constant accelerations a_g (m, 6) = [a; α] over the step (how a robot
    integrates under a load held over the step): p = p₀ + h v₀ + ½h² a, R = exp(S(h ω₀ + ½h² α)) R₀,
    v = v₀ + h a, ω = ω₀ + h α, and A, AL = a, α.  SI units, world axes."""
    E = np.empty((3, 3))
    for k in range(P0.shape[0]):
        for i in range(3):
            a, al = a_g[k, i], a_g[k, 3 + i]
            P[k, i] = P0[k, i] + h * V0[k, i] + 0.5 * h * h * a
            V[k, i] = V0[k, i] + h * a
            W[k, i] = W0[k, i] + h * al
            A[k, i] = a
            AL[k, i] = al
        _exp_so3(h * W0[k, 0] + 0.5 * h * h * a_g[k, 3], h * W0[k, 1] + 0.5 * h * h * a_g[k, 4],
                 h * W0[k, 2] + 0.5 * h * h * a_g[k, 5], E)
        _rotate_left(E, Rg0[k], Rg[k])


@numba.njit(inline="always", **_OPTS)
def _rotate_blocks(Q, src, dst, transpose):
    """dst = Q̃ src (or Q̃ᵀ src with ``transpose``) for Q̃ = diag(Q, Q, …) acting on consecutive 3-blocks."""
    for b in range(src.size // 3):
        o = 3 * b
        s0, s1, s2 = src[o], src[o + 1], src[o + 2]
        for i in range(3):
            if transpose:
                dst[o + i] = Q[0, i] * s0 + Q[1, i] * s1 + Q[2, i] * s2
            else:
                dst[o + i] = Q[i, 0] * s0 + Q[i, 1] * s1 + Q[i, 2] * s2


@numba.njit(numba.void(_f8_1, _i8_1, _f8_2, _f8_1), **_OPTS)
def corotated_residual_kernel(r, free, Q, out):
    """out = Q̃ᵀ r_f: the free part of the residual r (ndof,) in the factorization's frame (Q̃ = diag(Q, …) on
    every 3-block; :func:`newton_update_kernel`)."""
    rf = np.empty(free.size)
    for i in range(free.size):
        rf[i] = r[free[i]]
    _rotate_blocks(Q, rf, out, True)


@numba.njit(numba.void(_f8_1, _i8_1, _f8_2, _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_1, _f8_2, _f8_2, _f8_3, _f8_2,
                       _f8_2, numba.float64, _f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_2), **_OPTS)
def newton_update_kernel(y, free, Q, S_obj, Lam, T3, X, rg, a_vec, a_g, P0, Rg0, V0, W0, h, P, Rg, V, W, A, AL):
    """One Newton update of the generalized-α accelerations, with the Newton matrix factorized in a configuration
    rotated by Qᵀ from the current one (co-rotated reuse: for a rigid rotation Q of the object since the
    factorization, A = Q̃ A_f Q̃ᵀ with Q̃ = diag(Q, …) on every 3-block of DOFs, and the grasp quantities S_obj, X,
    T3 transform alike; Q = I is the plain reuse).

    y = A_f⁻¹ Q̃ᵀ r_f (the factorization's solve of :func:`corotated_residual_kernel`'s output).  Prescribed
    grasps (Lam empty): a_f −= Q̃ y.  Attached grasps: the Schur complement on the grasp coordinates,
    (S_obj + Q̃ᵀ diag(Λ_k) Q̃) δ' = Q̃ᵀ r_g − T3 y (Gaussian elimination with partial pivoting, 6m unknowns),
    a_f −= Q̃ (y − X δ'), ā −= Q̃ δ' and the grasp frames' motions at t + h for the new ā from their motions at t
    (P0, Rg0, V0, W0; :func:`frames_constant_acceleration_kernel` into P, Rg, V, W, A, AL) (``dynamics``
    docstring)."""
    n = free.size
    rf = np.empty(n)
    m = Lam.shape[0]
    if m == 0:
        _rotate_blocks(Q, y, rf, False)
        for i in range(n):
            a_vec[free[i]] -= rf[i]
        return
    k6 = 6 * m
    rgw = np.empty(k6)
    rgr = np.empty(k6)
    for i in range(k6):
        rgw[i] = rg[i // 6, i % 6]
    _rotate_blocks(Q, rgw, rgr, True)
    S = np.empty((k6, k6 + 1))                          # [S | rhs] in the factorization frame
    for i in range(k6):
        for j in range(k6):
            S[i, j] = S_obj[i, j]
        acc = 0.0
        for c in range(n):
            acc += T3[i, c] * y[c]
        S[i, k6] = rgr[i] - acc
    for k in range(m):                                  # + Qᵀ Λ_k Q, 3 × 3 block by block
        for bi in range(2):
            for bj in range(2):
                for i in range(3):
                    for j in range(3):
                        acc = 0.0
                        for u in range(3):
                            for w in range(3):
                                acc += Q[u, i] * Lam[k, 3 * bi + u, 3 * bj + w] * Q[w, j]
                        S[6 * k + 3 * bi + i, 6 * k + 3 * bj + j] += acc
    for c in range(k6):                                 # elimination with partial pivoting
        piv, best = c, abs(S[c, c])
        for i in range(c + 1, k6):
            if abs(S[i, c]) > best:
                piv, best = i, abs(S[i, c])
        if piv != c:
            for j in range(c, k6 + 1):
                S[c, j], S[piv, j] = S[piv, j], S[c, j]
        for i in range(c + 1, k6):
            f = S[i, c] / S[c, c]
            if f != 0.0:
                for j in range(c, k6 + 1):
                    S[i, j] -= f * S[c, j]
    dg = np.empty(k6)
    for i in range(k6 - 1, -1, -1):
        acc = S[i, k6]
        for j in range(i + 1, k6):
            acc -= S[i, j] * dg[j]
        dg[i] = acc / S[i, i]
    z = np.empty(n)
    for i in range(n):
        acc = y[i]
        for j in range(k6):
            acc -= X[i, j] * dg[j]
        z[i] = acc
    _rotate_blocks(Q, z, rf, False)
    for i in range(n):
        a_vec[free[i]] -= rf[i]
    _rotate_blocks(Q, dg, rgw, False)
    for i in range(k6):
        a_g[i // 6, i % 6] -= rgw[i]
    frames_constant_acceleration_kernel(P0, Rg0, V0, W0, a_g, h, P, Rg, V, W, A, AL)


@numba.njit(numba.void(_f8_2, _f8_3, _f8_2, _f8_2, _f8_2, _f8_3, _f8_2, _f8_2, _i8_1, numba.int32[::1],
                       numba.int32[::1], numba.int32[::1], _f8_1, numba.int32[::1], numba.int32[::1], _f8_1, _f8_2,
                       _f8_1, _f8_1), **_OPTS)
def grasp_resync_kernel(x0, R0, v0, w0, x1, R1, v1, w1, nodes, slot, Kp, Ki, Kx, Cp, Ci, Cx, Q, g0, g1):
    """First-order update of the residual forces after the grasped nodes moved: g₁ = g₀ + K δu + C δv with
    δu = [x₁ − x₀; vee(skew(R₁ R₀ᵀ))] (small-angle rotation vector, exact to O(θ³)) and δv = [v₁ − v₀; ω₁ − ω₀]
    of the grasped nodes (6-DOF nodes: rotation parts too); K, C (ndof × n_fixed CSR: Kp, Ki, Kx / Cp, Ci, Cx) the
    last tangents' grasped columns, slot[d j + c] the column of node nodes[j]'s DOF c, taken in a configuration
    rotated by Qᵀ from the current one (co-rotated: K = Q̃ K_f Q̃ᵀ, see :func:`newton_update_kernel`)."""
    N = x0.shape[0]
    d = g0.size // N
    nf = slot.size
    du, dv = np.empty(nf), np.empty(nf)
    Rd = np.empty((3, 3))
    for j in range(nodes.size):
        n = nodes[j]
        for c in range(3):
            du[slot[d * j + c]] = x1[n, c] - x0[n, c]
            dv[slot[d * j + c]] = v1[n, c] - v0[n, c]
        if d == 6:
            for a in range(3):
                for b in range(3):
                    Rd[a, b] = R1[n, a, 0] * R0[n, b, 0] + R1[n, a, 1] * R0[n, b, 1] + R1[n, a, 2] * R0[n, b, 2]
            du[slot[d * j + 3]] = 0.5 * (Rd[2, 1] - Rd[1, 2])
            du[slot[d * j + 4]] = 0.5 * (Rd[0, 2] - Rd[2, 0])
            du[slot[d * j + 5]] = 0.5 * (Rd[1, 0] - Rd[0, 1])
            for c in range(3):
                dv[slot[d * j + 3 + c]] = w1[n, c] - w0[n, c]
    du_f, dv_f = np.empty(nf), np.empty(nf)
    _rotate_blocks(Q, du, du_f, True)
    _rotate_blocks(Q, dv, dv_f, True)
    dg_f, dg = np.empty(g0.size), np.empty(g0.size)
    for i in range(g0.size):
        acc = 0.0
        for p in range(Kp[i], Kp[i + 1]):
            acc += Kx[p] * du_f[Ki[p]]
        acc2 = 0.0
        for p in range(Cp[i], Cp[i + 1]):
            acc2 += Cx[p] * dv_f[Ci[p]]
        dg_f[i] = acc + acc2
    _rotate_blocks(Q, dg_f, dg, False)
    for i in range(g0.size):
        g1[i] = g0[i] + dg[i]


KERNELS = (beam_von_mises_kernel, tet_von_mises_kernel, tet_forces_kernel, tet_stress_kernel, beam_deformations_kernel,
           beam_forces_kernel, so3_exp_kernel, newmark_update_kernel, apply_grasps_kernel, ga_predict_kernel,
           inertia_kernel, grasp_wrench_kernel, ga_residual_kernel, frames_constant_acceleration_kernel,
           corotated_residual_kernel, newton_update_kernel, grasp_resync_kernel)

if __name__ == "__main__":   # make venv: compile (or load) every kernel into the cache
    from mm_dynamics.kernels import print_cache_report

    print_cache_report(KERNELS)
