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


KERNELS = (beam_von_mises_kernel, tet_von_mises_kernel)

if __name__ == "__main__":   # make venv: compile (or load) every kernel into the cache
    from mm_dynamics.kernels import print_cache_report

    print_cache_report(KERNELS)
