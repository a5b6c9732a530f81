"""The shared element pattern (assembly.Pattern) and the integrator's factorization reuse through large rotations."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from conftest import CONFIG
from mm_object_fem.assembly import Pattern
from mm_object_fem.dynamics import GeneralizedAlpha, GraspMotion
from mm_object_fem.model import load_object
from mm_object_fem.so3 import rotation_exp


def test_pattern_assembles_like_a_coo_sum_and_gathers_submatrices():
    rng = np.random.default_rng(4)
    ndof, E, k = 40, 25, 6
    dofs = np.array([rng.choice(ndof, k, replace=False) for _ in range(E)])
    pat = Pattern(dofs, ndof)
    blocks = rng.normal(size=(E, k, k))
    rows = np.repeat(dofs, k, axis=1).ravel()
    cols = np.tile(dofs, (1, k)).ravel()
    ref = sp.coo_matrix((blocks.ravel(), (rows, cols)), shape=(ndof, ndof)).toarray()
    A = pat.csr(pat.assemble(blocks))
    assert np.array_equal(A.indices, np.concatenate([np.sort(A.indices[A.indptr[i]:A.indptr[i + 1]])
                                                     for i in range(ndof)]))
    np.testing.assert_allclose(A.toarray(), ref, rtol=0, atol=1e-12)
    # positions of pattern entries, −1 outside it; data_of inverts csr
    np.testing.assert_array_equal(pat.positions(rows[:50], cols[:50]) >= 0, True)
    outside = np.argwhere(ref == 0.0)
    outside = outside[[not np.any((rows == r) & (cols == c)) for r, c in outside]]
    assert np.all(pat.positions(outside[:, 0], outside[:, 1]) == -1)
    np.testing.assert_allclose(pat.data_of(A), A.data, atol=0)
    r_sel, c_sel = np.sort(rng.choice(ndof, 15, replace=False)), np.sort(rng.choice(ndof, 20, replace=False))
    ptr, ind, src = pat.submatrix(r_sel, c_sel)
    sub = sp.csr_matrix((A.data[src], ind, ptr), shape=(r_sel.size, c_sel.size)).toarray()
    np.testing.assert_array_equal(sub, A.toarray()[np.ix_(r_sel, c_sel)])


def _spinning_grasps(obj, omega: float, T: float = 0.2):
    """Both grasp frames of the object turning rigidly about the vertical through the origin, the spin rate
    ramping from 0 to ω [rad/s] over T (quintic smoothstep q(s), s = t/T): w = ω q, θ = ω T ∫q = ω T s⁴(5/2 − 3s + s²),
    then θ = ω (t − T/2)."""
    P0 = {g: obj.grasp_points[g] for g in obj.grasp_nodes}

    def grasps(t):
        s = min(t / T, 1.0)
        w = omega * s ** 3 * (10 - 15 * s + 6 * s * s)
        al = omega * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / T if t < T else 0.0
        th = omega * T * s ** 4 * (2.5 - 3 * s + s * s) if t < T else omega * (t - T / 2)
        R = rotation_exp(np.array([0.0, 0.0, th]))
        wv, av = np.array([0.0, 0.0, w]), np.array([0.0, 0.0, al])
        out = {}
        for g, p in P0.items():
            r = R @ p
            out[g] = GraspMotion(r, R, np.cross(wv, r), wv, np.cross(av, r) + np.cross(wv, np.cross(wv, r)), av)
        return out
    return grasps


def test_factorization_reuse_through_a_quarter_turn_matches_full_newton():
    """The log held at two grasps (prescribed) turned rigidly by 90° about the vertical in about 1 s: once the spin
    is up (after 0.3 s) the co-rotated reuse of the factorization converges in ≤ 4 iterations and never
    refactorizes while the object turns, and it gives the states of full Newton (refactorized at every iteration)
    to the Newton tolerance."""
    obj = load_object(CONFIG / "objects" / "log.yaml")
    names = tuple(obj.grasp_nodes)
    grasps = _spinning_grasps(obj, np.pi / 2)
    reuse = GeneralizedAlpha(obj, 0.005, grasped=names)
    full = GeneralizedAlpha(obj, 0.005, grasped=names, reuse_iterations=0)
    s_r, s_f = reuse.initial_state(grasps=grasps), full.initial_state(grasps=grasps)
    iters = []
    for k in range(220):                      # 1.1 s: past 90°
        if k == 60:
            f_spun_up = reuse.factorizations
        s_r, info = reuse.step(s_r, grasps)
        s_f, _ = full.step(s_f, grasps)
        iters.append(info.iterations)
    assert reuse.factorizations == f_spun_up <= 2, (f_spun_up, reuse.factorizations)
    assert max(iters[60:]) <= 4, max(iters[60:])
    assert full.factorizations > 200
    scale = np.abs(s_f.x - obj.nodes0).max()
    assert np.abs(s_r.x - s_f.x).max() <= 1e-6 * scale, np.abs(s_r.x - s_f.x).max()
    Rz = rotation_exp(np.array([0.0, 0.0, np.pi / 2 * (1.1 - 0.1)]))
    assert np.abs(s_r.R[0] - Rz).max() < 1e-3            # it did turn by 90°
