"""Compiled kernels of the stability margins (numba; the cache and the rules of ``mm_dynamics.kernels``: explicit
signatures, ``cache=True``, no fastmath).  ``stability.py`` documents the measures; these are their only
implementation."""

from __future__ import annotations

import math

from mm_dynamics.kernels import _OPTS, _f8_1, _f8_2, _i8_1  # sets NUMBA_CACHE_DIR before numba is imported

import numba  # noqa: E402
import numpy as np  # noqa: E402


@numba.njit(_i8_1(_f8_2), **_OPTS)
def support_polygon_kernel(points):
    """Indices of the points (n, ≥2) on their convex hull in the ground plane, counterclockwise from above
    (Andrew's monotone chain on (x, y); collinear points dropped)."""
    n = points.shape[0]
    order = np.arange(n)
    for i in range(1, n):                      # insertion sort by (x, y): stable, n is a handful of wheels
        k = order[i]
        j = i - 1
        while j >= 0 and (points[order[j], 0] > points[k, 0]
                          or (points[order[j], 0] == points[k, 0] and points[order[j], 1] > points[k, 1])):
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = k
    hull = np.empty(2 * n + 1, dtype=np.int64)
    m = 0
    for sweep in range(2):
        start = m
        for ii in range(n):
            i = order[ii] if sweep == 0 else order[n - 1 - ii]
            while m - start >= 2:
                o, a = hull[m - 2], hull[m - 1]
                turn = ((points[a, 0] - points[o, 0]) * (points[i, 1] - points[o, 1])
                        - (points[a, 1] - points[o, 1]) * (points[i, 0] - points[o, 0]))
                if turn <= 0.0:
                    m -= 1
                else:
                    break
            hull[m] = i
            m += 1
        m -= 1                                 # the last point of each chain starts the other
    return hull[:m].copy()


@numba.njit(numba.float64(_f8_2, _f8_1, _f8_1, _f8_1, _f8_1), **_OPTS)
def force_angle_kernel(contacts, p_c, f_r, n_r, theta):
    """Papadopoulos–Rey force-angle measure α = min_i θ_i ‖f_r‖ [N rad]; θ_i [rad] into ``theta`` (n,).

    contacts (n, 3) in support-polygon order; tip-over axis i from contact i to i+1, â_i its direction,
    l_i = (I − â_iâ_iᵀ)(p_{i+1} − p_c), the axis moment n_i = â_iâ_iᵀ n_r replaced by the couple
    f_i* = (I − â_iâ_iᵀ) f_r + (l̂_i × n_i)/‖l_i‖; θ_i the angle from l_i to f_i*, positive towards the inside."""
    n = contacts.shape[0]
    best = math.inf
    for i in range(n):
        j = (i + 1) % n
        a0, a1, a2 = contacts[j, 0] - contacts[i, 0], contacts[j, 1] - contacts[i, 1], contacts[j, 2] - contacts[i, 2]
        an = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        a0, a1, a2 = a0 / an, a1 / an, a2 / an
        r0, r1, r2 = contacts[j, 0] - p_c[0], contacts[j, 1] - p_c[1], contacts[j, 2] - p_c[2]
        ar = a0 * r0 + a1 * r1 + a2 * r2
        l0, l1, l2 = r0 - a0 * ar, r1 - a1 * ar, r2 - a2 * ar
        ln = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        h0, h1, h2 = l0 / ln, l1 / ln, l2 / ln
        af = a0 * f_r[0] + a1 * f_r[1] + a2 * f_r[2]
        an_r = a0 * n_r[0] + a1 * n_r[1] + a2 * n_r[2]
        m0, m1, m2 = a0 * an_r, a1 * an_r, a2 * an_r            # n_i
        s0 = f_r[0] - a0 * af + (h1 * m2 - h2 * m1) / ln
        s1 = f_r[1] - a1 * af + (h2 * m0 - h0 * m2) / ln
        s2 = f_r[2] - a2 * af + (h0 * m1 - h1 * m0) / ln
        sn = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
        s0, s1, s2 = s0 / sn, s1 / sn, s2 / sn
        side = (h1 * s2 - h2 * s1) * a0 + (h2 * s0 - h0 * s2) * a1 + (h0 * s1 - h1 * s0) * a2
        c = min(1.0, max(-1.0, s0 * h0 + s1 * h1 + s2 * h2))
        theta[i] = math.acos(c) if side >= 0.0 else -math.acos(c)
        best = min(best, theta[i])
    return best * math.sqrt(f_r[0] * f_r[0] + f_r[1] * f_r[1] + f_r[2] * f_r[2])


@numba.njit(numba.float64(_f8_2, numba.float64, numba.float64), **_OPTS)
def polygon_margin_kernel(polygon_xy, px, py):
    """Signed distance [m] from (px, py) to the nearest edge of a counterclockwise convex polygon (> 0 inside)."""
    n = polygon_xy.shape[0]
    d = math.inf
    for i in range(n):
        j = (i + 1) % n
        e0, e1 = polygon_xy[j, 0] - polygon_xy[i, 0], polygon_xy[j, 1] - polygon_xy[i, 1]
        en = math.sqrt(e0 * e0 + e1 * e1)
        d = min(d, ((px - polygon_xy[i, 0]) * -e1 + (py - polygon_xy[i, 1]) * e0) / en)
    return d


@numba.njit(numba.void(_f8_2, _f8_1, _f8_1, _f8_1, _f8_1), **_OPTS)
def tipover_measures_kernel(points, p_c, f_r, n_r, out):
    """The tip-over measures of one robot in one call: out = [force-angle measure α [N rad], ZMP x, ZMP y [m],
    ZMP margin [m]] from the contact points (any order; their support polygon is taken here), the mass center
    p_c and the net non-ground force f_r and moment n_r at p_c (``stability.stability_margins``)."""
    order = support_polygon_kernel(points)
    pts = np.empty((order.shape[0], 3))
    xy = np.empty((order.shape[0], 2))
    for i in range(order.shape[0]):
        for c in range(3):
            pts[i, c] = points[order[i], c]
        xy[i, 0], xy[i, 1] = pts[i, 0], pts[i, 1]
    out[0] = force_angle_kernel(pts, p_c, f_r, n_r, np.empty(order.shape[0]))
    fz = f_r[2]                        # the ZMP on z = 0: no horizontal moment of (f_r, n_r at p_c) about it
    out[1] = p_c[0] - (n_r[1] + p_c[2] * f_r[0]) / fz
    out[2] = p_c[1] - (p_c[2] * f_r[1] - n_r[0]) / fz
    out[3] = polygon_margin_kernel(xy, out[1], out[2])


@numba.njit(numba.int64(numba.int64, _f8_2, _f8_1, _f8_1, _f8_2, _f8_1, numba.float64, _f8_1, _f8_2, _f8_1, _f8_1,
                        numba.boolean, numba.boolean, numba.float64, numba.boolean, _f8_2, _f8_1, _i8_1,
                        numba.int64), **_OPTS)
def robot_rows_kernel(k, D, normal, n_floor, T, tang, friction, u0, U, u_max, W0, normal_on, friction_on,
                      grasp_limit, torque_on, C, u, tag, row):
    """Write robot k's rows of the distribution QP C G ≤ u (``force_distribution.distribute`` gives them) into
    C[row:, 6k:6k+6], u and tag (group numbers 0–3: normal, friction, grasp force, torque) and return the next
    free row.  G⁰ = −W⁰ is the point the rows are linearized about; ``grasp_limit`` NaN leaves the grasp rows
    out, infinite entries of u_max their torque rows."""
    c0 = 6 * k
    w = normal.shape[0]
    G0 = -W0
    if normal_on:                  # D G ≤ N − N_floor + D G⁰
        for j in range(w):
            acc = normal[j] - n_floor[j]
            for c in range(6):
                C[row, c0 + c] = D[j, c]
                acc += D[j, c] * G0[c]
            u[row] = acc
            tag[row] = 0
            row += 1
    if friction_on:                # s·F_t(G) ≤ η N(G) for the pyramid's sign pairs s
        for j in range(w):
            for a in range(4):
                s1 = 1.0 if a < 2 else -1.0
                s2 = 1.0 if a % 2 == 0 else -1.0
                acc = friction * normal[j] - (s1 * tang[2 * j] + s2 * tang[2 * j + 1])
                for c in range(6):
                    v = s1 * T[2 * j, c] + s2 * T[2 * j + 1, c] + friction * D[j, c]
                    C[row, c0 + c] = v
                    acc += v * G0[c]
                u[row] = acc
                tag[row] = 1
                row += 1
    if not math.isnan(grasp_limit):   # |G_x| + |G_y| + |G_z| ≤ f_max: the octahedron's 8 faces
        for a in range(8):
            C[row, c0 + 0] = 1.0 if a < 4 else -1.0
            C[row, c0 + 1] = 1.0 if a % 4 < 2 else -1.0
            C[row, c0 + 2] = 1.0 if a % 2 == 0 else -1.0
            u[row] = grasp_limit
            tag[row] = 2
            row += 1
    if torque_on:                  # |u⁰ + U (G − G⁰)| ≤ u_max: all the +U rows, then all the −U rows
        for sign in (1.0, -1.0):
            for i in range(u_max.shape[0]):
                if not math.isfinite(u_max[i]):
                    continue
                c = u0[i]
                for cc in range(6):
                    c -= U[i, cc] * G0[cc]
                for cc in range(6):
                    C[row, c0 + cc] = sign * U[i, cc]
                u[row] = u_max[i] - sign * c
                tag[row] = 3
                row += 1
    return row


@numba.njit(numba.float64(_f8_2, _f8_1, _f8_1, _i8_1, numba.float64, _f8_1, _f8_1, numba.boolean[::1],
                          numba.boolean[::1]), **_OPTS)
def row_violation_kernel(C, u, x, tag, active_tol, viol, worst, active, present):
    """Scaled violation of every row of C x ≤ u at x, (C_i x − u_i) / max(1, |u_i|, Σ_j |C_ij x_j|) into ``viol``
    (≤ 0 where the row holds); per row group (``tag``): the largest into ``worst`` (start it at −inf), whether a
    row is active (slack u_i − C_i x < active_tol) into ``active`` and whether the group has rows into
    ``present``.  Returns the largest violation (−inf without rows)."""
    best = -math.inf
    for i in range(C.shape[0]):
        cx = 0.0
        ax = 0.0
        for j in range(C.shape[1]):
            cx += C[i, j] * x[j]
            ax += abs(C[i, j]) * abs(x[j])
        v = (cx - u[i]) / max(1.0, max(abs(u[i]), ax))
        viol[i] = v
        g = tag[i]
        present[g] = True
        if v > worst[g]:
            worst[g] = v
        if u[i] - cx < active_tol:
            active[g] = True
        if v > best:
            best = v
    return best


KERNELS = (support_polygon_kernel, force_angle_kernel, polygon_margin_kernel, tipover_measures_kernel, robot_rows_kernel, row_violation_kernel)


if __name__ == "__main__":   # make venv: compile (or load) every kernel into the cache
    from mm_dynamics.kernels import print_cache_report

    print_cache_report(KERNELS)
