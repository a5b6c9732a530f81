"""Co-rotational 3D frame elements (mm_object_fem.elements.beam) against beam theory closed forms.

Reference object: polymer beam L = 2.0 m, section 0.10 m wide × 0.05 m high, E = 0.5 GPa,
ν = 0.4, ρ = 1100 kg/m³, along world x, up = z (local y = world y = width, local z = world z).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse.linalg as spla
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from mm_object_fem.elements.base import InternalForces
from mm_object_fem.elements.beam import CorotationalBeams
from mm_object_fem.elements.sections import CircularSection, RectangularSection, TubeSection

L, W, H = 2.0, 0.10, 0.05
E, NU, RHO = 0.5e9, 0.4, 1100.0
G = E / (2 * (1 + NU))
SEC = RectangularSection(W, H)
A, IY, IZ, J = SEC.area, SEC.Iy, SEC.Iz, SEC.J


def straight(n, length=L, direction=(1.0, 0.0, 0.0), section=SEC, **kw):
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    X = np.linspace(0.0, length, n + 1)[:, None] * d
    seg = np.c_[np.arange(n), np.arange(1, n + 1)]
    return CorotationalBeams(X, seg, section, E, NU, RHO, **kw), X


def eye_R(n_nodes):
    return np.tile(np.eye(3), (n_nodes, 1, 1))


def apply_increment(x, R, d):
    d = np.asarray(d).reshape(-1, 6)
    return x + d[:, :3], Rotation.from_rotvec(d[:, 3:]).as_matrix() @ R


def blockdiag_rot(Q, n_nodes):
    """(6N, 6N) rotation of every 3-vector block (forces and moments)."""
    return np.kron(np.eye(2 * n_nodes), Q)


def solve_linear(b, fixed, f):
    K = b.stiffness_matrix().tocsc()
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    u = np.zeros(K.shape[0])
    u[free] = spla.spsolve(K[free][:, free], f[free])
    return u


def random_deformed(b, X, rng, scale):
    """Reference configuration rigidly moved plus a random deformation increment of size `scale`."""
    Q = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    x = X @ Q.T + rng.normal(size=3)
    R = np.tile(Q, (b.n_nodes, 1, 1))
    return apply_increment(x, R, scale * rng.normal(size=6 * b.n_nodes))


# ---------------------------------------------------------------------------------------------
# Section properties
# ---------------------------------------------------------------------------------------------

def test_section_properties():
    assert A == pytest.approx(0.005, rel=1e-15)
    assert IY == pytest.approx(W * H ** 3 / 12, rel=1e-15)     # vertical bending (about local y)
    assert IZ == pytest.approx(H * W ** 3 / 12, rel=1e-15)
    # St Venant series: square k1 = 0.1406, k2 = 0.208 (Timoshenko & Goodier table, §109);
    # Roark's fit b t³ [1/3 − 0.21 (t/b)(1 − (t/b)⁴/12)] within 0.5 % for b/t = 2
    sq = RectangularSection(1.0, 1.0)
    assert sq.J == pytest.approx(0.1406, abs=1e-4)
    assert 1.0 / sq.torsion_stress_per_torque == pytest.approx(0.208, abs=1e-3)
    roark = W * H ** 3 * (1 / 3 - 0.21 * (H / W) * (1 - (H / W) ** 4 / 12))
    assert J == pytest.approx(roark, rel=5e-3)
    assert RectangularSection(0.05, 0.10).J == pytest.approx(J, rel=1e-14)  # symmetric in b, t
    # very thin strip → b t³/3
    thin = RectangularSection(1.0, 1e-3)
    assert thin.J == pytest.approx(1e-9 / 3 * (1 - 0.630 * 1e-3), rel=1e-5)
    c = CircularSection(0.03)
    assert c.J == pytest.approx(np.pi * 0.03 ** 4 / 2)
    assert c.Iy == c.Iz == pytest.approx(np.pi * 0.03 ** 4 / 4)
    t = TubeSection(0.05, 0.04)
    assert t.area == pytest.approx(np.pi * (0.05 ** 2 - 0.04 ** 2))
    assert t.J == pytest.approx(np.pi * (0.05 ** 4 - 0.04 ** 4) / 2)
    assert t.torsion_stress_per_torque == pytest.approx(0.05 / t.J)


# ---------------------------------------------------------------------------------------------
# Free-free modes
# ---------------------------------------------------------------------------------------------

def _free_free_betaL(k):
    """k-th positive root of cos x cosh x = 1 (k = 1, 2, ...)."""
    fun = lambda x: np.cos(x) * np.cosh(x) - 1.0
    lo = (k + 0.5) * np.pi - 0.5
    return brentq(fun, lo, (k + 0.5) * np.pi + 0.5)


def _slope_ratio(bL):
    """∫φ'² dx / ∫φ² dx over [0, L] for the free-free EB mode with root bL (trapezoid, 20001 pts)."""
    b = bL / L
    s = (np.cosh(bL) - np.cos(bL)) / (np.sinh(bL) - np.sin(bL))
    xs = np.linspace(0.0, L, 20001)
    phi = np.cosh(b * xs) + np.cos(b * xs) - s * (np.sinh(b * xs) + np.sin(b * xs))
    dphi = b * (np.sinh(b * xs) - np.sin(b * xs) - s * (np.cosh(b * xs) + np.cos(b * xs)))
    return np.trapezoid(dphi ** 2, xs) / np.trapezoid(phi ** 2, xs)


@pytest.mark.parametrize("lumped", [False, True])
def test_free_free_modes(lumped):
    n = 40
    b, _ = straight(n)
    K = b.stiffness_matrix().toarray()
    M = b.mass_matrix(lumped=lumped).toarray()
    w2, V = sla.eigh(K, M)
    f = np.sign(w2) * np.sqrt(np.abs(w2)) / (2 * np.pi)
    assert np.all(np.abs(f[:6]) < 1e-3), f[:8]
    assert f[6] > 1.0, f[:8]                                   # exactly six rigid modes

    # kinetic-energy fraction of each mode per DOF type
    frac = {}
    MV = M @ V
    for name, k in (("ux", 0), ("uy", 1), ("uz", 2), ("rx", 3)):
        frac[name] = np.sum(V[k::6] * MV[k::6], axis=0)

    def modes(kind):
        return [i for i in range(6, len(f)) if frac[kind][i] > 0.5]

    bl = [_free_free_betaL(1), _free_free_betaL(2)]
    assert bl[0] == pytest.approx(4.730040745, abs=1e-8)
    errors = {}
    for plane, kind, I in (("vertical x-z (Iy)", "uz", IY), ("horizontal x-y (Iz)", "uy", IZ)):
        idx = modes(kind)
        for j in range(2):
            f_eb = bl[j] ** 2 / (2 * np.pi * L ** 2) * np.sqrt(E * I / (RHO * A))
            err_eb = f[idx[j]] / f_eb - 1.0
            # the model carries nodal rotary inertia, pure EB does not: Rayleigh's correction
            # f_R = f_EB / sqrt(1 + r² ∫φ'²/∫φ²), r² = I/A, φ the EB free-free mode shape
            f_r = f_eb / np.sqrt(1.0 + I / A * _slope_ratio(bl[j]))
            err_r = f[idx[j]] / f_r - 1.0
            errors[(plane, j + 1)] = (err_eb, err_r)
            if j == 0:
                assert abs(err_eb) < 0.01, (plane, f[idx[j]], f_eb)
            assert abs(err_r) < 5e-3, (plane, j + 1, f[idx[j]], f_r)
        # same discretization error in both planes once rotary inertia is accounted for
    for j in (1, 2):
        assert abs(errors[("vertical x-z (Iy)", j)][1] - errors[("horizontal x-y (Iz)", j)][1]) < 2e-4
    # first torsion and axial modes (free-free: f = 1/(2L) sqrt(GJ/(ρ Ip)), 1/(2L) sqrt(E/ρ))
    f_t = 1 / (2 * L) * np.sqrt(G * J / (RHO * (IY + IZ)))
    f_a = 1 / (2 * L) * np.sqrt(E / RHO)
    assert f[modes("rx")[0]] == pytest.approx(f_t, rel=0.01)
    assert f[modes("ux")[0]] == pytest.approx(f_a, rel=0.01)
    # the vertical plane is the softer one: first elastic mode is vertical bending
    assert frac["uz"][6] > 0.5
    print(f"free-free (lumped={lumped}) rel. errors (vs EB, vs EB+rotary inertia):",
          {k: (f"{a:+.2e}", f"{r:+.2e}") for k, (a, r) in errors.items()})


# ---------------------------------------------------------------------------------------------
# Linear statics
# ---------------------------------------------------------------------------------------------

def test_cantilever_tip_load_and_torsion():
    n = 10
    b, _ = straight(n)
    nd = 6 * (n + 1)
    fixed = np.arange(6)
    P, T = 50.0, 20.0
    for dof, I in ((2, IY), (1, IZ)):
        f = np.zeros(nd)
        f[6 * n + dof] = P
        u = solve_linear(b, fixed, f)
        assert u[6 * n + dof] == pytest.approx(P * L ** 3 / (3 * E * I), rel=1e-6)
        # tip rotation P L²/(2EI) (sign: +z load turns about −y, +y load about +z)
        rot = u[6 * n + (4 if dof == 2 else 5)]
        assert abs(rot) == pytest.approx(P * L ** 2 / (2 * E * I), rel=1e-6)
    f = np.zeros(nd)
    f[6 * n + 3] = T
    u = solve_linear(b, fixed, f)
    assert u[6 * n + 3] == pytest.approx(T * L / (G * J), rel=1e-6)
    f = np.zeros(nd)
    f[6 * n] = P
    assert solve_linear(b, fixed, f)[6 * n] == pytest.approx(P * L / (E * A), rel=1e-6)


def test_cantilever_timoshenko_shear_term():
    n = 10
    b, _ = straight(n, timoshenko=True)
    kappa = 10 * (1 + NU) / (12 + 11 * NU)
    P = 50.0
    for dof, I in ((2, IY), (1, IZ)):
        f = np.zeros(6 * (n + 1))
        f[6 * n + dof] = P
        u = solve_linear(b, np.arange(6), f)
        expected = P * L ** 3 / (3 * E * I) + P * L / (kappa * G * A)
        assert u[6 * n + dof] == pytest.approx(expected, rel=1e-6)
        assert u[6 * n + dof] > P * L ** 3 / (3 * E * I) * (1 + 1e-4)


def _two_support_closed_form(q, EI, a, s):
    """Downward deflection of a beam on two point supports with equal overhangs a, span s,
    uniform load q (Euler–Bernoulli, superposition):
    midspan = 5 q s⁴/(384 EI) − M_s s²/(8 EI) with the support (hogging) moment M_s = q a²/2;
    free end = q a⁴/(8 EI) (overhang as a cantilever) − a θ_s, with the support rotation
    θ_s = q s³/(24 EI) − M_s s/(2 EI) of the span (positive lifts the overhang)."""
    Ms = q * a ** 2 / 2
    mid = 5 * q * s ** 4 / (384 * EI) - Ms * s ** 2 / (8 * EI)
    theta_s = q * s ** 3 / (24 * EI) - Ms * s / (2 * EI)
    end = q * a ** 4 / (8 * EI) - a * theta_s
    return mid, end


def _self_weight_two_supports(n, consistent_load=False):
    b, X = straight(n)
    nd = 6 * (n + 1)
    g = np.zeros(nd)
    g[2::6] = -9.81
    f = b.mass_matrix() @ g                  # translational gravity: ρ A l/2 per element end
    if consistent_load:                      # + the Hermite end moments ±q h²/12 at the free ends
        q, h = RHO * A * 9.81, L / n         # (θ_y = −dw/dx; interior moments cancel pairwise)
        f[4] += q * h ** 2 / 12
        f[6 * n + 4] -= q * h ** 2 / 12
    ia, ib = round(0.4 / L * n), round(1.6 / L * n)
    assert np.isclose(X[ia, 0], 0.4) and np.isclose(X[ib, 0], 1.6)
    fixed = [6 * ia, 6 * ia + 1, 6 * ia + 2, 6 * ia + 3, 6 * ib + 1, 6 * ib + 2]  # pin + roller
    u = solve_linear(b, fixed, f)
    return -u[2::6]                          # downward deflections


def test_self_weight_on_two_supports():
    q, EI = RHO * A * 9.81, E * IY
    mid, end = _two_support_closed_form(q, EI, 0.4, 1.2)
    assert mid > 0 > end                     # sags in the span, ends lift
    errs = []
    for n in (250, 500):
        w = _self_weight_two_supports(n)
        e_mid, e_end = w[n // 2] / mid - 1, w[0] / end - 1
        assert w[-1] == pytest.approx(w[0], rel=1e-6)
        errs.append((e_mid, e_end))
    assert abs(errs[-1][0]) < 1e-4 and abs(errs[-1][1]) < 1e-4, errs
    # the lumped-load error is O(h²)
    assert 3.5 < errs[0][1] / errs[1][1] < 4.5, errs
    # with the Hermite-consistent load the nodal deflections are exact on any mesh
    w = _self_weight_two_supports(20, consistent_load=True)
    assert w[10] == pytest.approx(mid, rel=1e-9) and w[0] == pytest.approx(end, rel=1e-9)
    print("two supports: rel. errors (mid, end) for n=250, 500:", errs)


# ---------------------------------------------------------------------------------------------
# Co-rotational kinematics: rigid motion, objectivity, damping
# ---------------------------------------------------------------------------------------------

def test_rigid_motion_gives_zero_forces():
    rng = np.random.default_rng(1)
    n = 40
    b, X = straight(n)
    R0 = eye_R(n + 1)
    axis = np.array([0.3, -0.8, 0.5])
    Q = Rotation.from_rotvec(np.pi / 2 * axis / np.linalg.norm(axis)).as_matrix()
    t = 10.0 * np.array([0.6, 0.0, -0.8])                 # 10 m translation
    # force scale: the elastic force of a 1 mm / 1 mrad deformation
    x_d, R_d = apply_increment(X, R0, 1e-3 * rng.normal(size=6 * (n + 1)))
    f_ref = np.abs(b.internal_forces(x_d, np.zeros_like(X), R_d).f_elastic).max()
    out = b.internal_forces(X @ Q.T + t, np.zeros_like(X), np.tile(Q, (n + 1, 1, 1)))
    assert np.abs(out.f_elastic).max() < 1e-10 * f_ref
    assert np.allclose(b.local_deformations(X @ Q.T + t, np.tile(Q, (n + 1, 1, 1))), 0, atol=1e-13)
    # the tangent at a rigidly moved reference is the rotated K0
    T = blockdiag_rot(Q, n + 1)
    K0 = b.stiffness_matrix().toarray()
    assert np.abs(out.K.toarray() - T @ K0 @ T.T).max() < 1e-9 * np.abs(K0).max()
    assert np.abs(b.internal_forces(X, 0 * X, R0).K.toarray() - K0).max() < 1e-12 * np.abs(K0).max()


def test_objectivity_of_forces_tangent_and_damping():
    rng = np.random.default_rng(2)
    n = 12
    b, X = straight(n)
    x, R = apply_increment(X, eye_R(n + 1), 0.05 * rng.normal(size=6 * (n + 1)))
    v, om = rng.normal(size=(n + 1, 3)), rng.normal(size=(n + 1, 3))
    Q = Rotation.from_rotvec([1.1, -0.4, 2.0]).as_matrix()
    t = np.array([10.0, -4.0, 1.0])
    a = b.internal_forces(x, v, R, om, alpha=2.0, beta=1e-3)
    r = b.internal_forces(x @ Q.T + t, v @ Q.T, Q @ R, om @ Q.T, alpha=2.0, beta=1e-3)
    T = blockdiag_rot(Q, n + 1)
    sc = np.abs(a.f_elastic).max()
    assert np.abs(r.f_elastic - T @ a.f_elastic).max() < 1e-10 * sc
    assert np.abs(r.f_damping - T @ a.f_damping).max() < 1e-10 * np.abs(a.f_damping).max()
    Ka, Kr = a.K.toarray(), r.K.toarray()
    assert np.abs(Kr - T @ Ka @ T.T).max() < 1e-10 * np.abs(Ka).max()
    Ca, Cr = a.C.toarray(), r.C.toarray()
    assert np.abs(Cr - T @ Ca @ T.T).max() < 1e-10 * np.abs(Ca).max()
    assert np.allclose(b.von_mises(x @ Q.T + t, Q @ R), b.von_mises(x, R), rtol=1e-10)


@pytest.mark.parametrize("deformed", [False, True])
def test_rigid_velocity_gives_zero_damping(deformed):
    rng = np.random.default_rng(3)
    n = 20
    b, X = straight(n)
    x, R = X.copy(), eye_R(n + 1)
    if deformed:
        x, R = random_deformed(b, X, rng, 0.05)
    V = np.array([1.5, -0.3, 0.7])          # m/s
    Om = np.array([0.4, 2.0, -1.0])         # rad/s
    c = x.mean(axis=0)
    alpha, beta = 3.0, 2e-3
    scale = np.abs(b.internal_forces(x, rng.normal(size=x.shape), R, rng.normal(size=x.shape),
                                     alpha, beta).f_damping).max()
    for v, om in ((np.tile(V, (n + 1, 1)), np.zeros((n + 1, 3))),
                  (np.cross(Om, x - c), np.tile(Om, (n + 1, 1))),
                  (V + np.cross(Om, x - c), np.tile(Om, (n + 1, 1)))):
        out = b.internal_forces(x, v, R, om, alpha, beta)
        assert np.abs(out.f_damping).max() < 1e-10 * scale
        assert np.abs(out.C @ np.c_[v, om].ravel()).max() < 1e-10 * scale


def test_damping_is_linear_symmetric_and_dissipative():
    rng = np.random.default_rng(4)
    n = 10
    b, X = straight(n)
    x, R = random_deformed(b, X, rng, 0.05)
    v, om = rng.normal(size=(n + 1, 3)), rng.normal(size=(n + 1, 3))
    out = b.internal_forces(x, v, R, om, alpha=2.0, beta=1e-3)
    vv = np.c_[v, om].ravel()
    C = out.C.toarray()
    assert np.allclose(C @ vv, out.f_damping, rtol=1e-12, atol=1e-12 * np.abs(out.f_damping).max())
    assert np.abs(C - C.T).max() < 1e-12 * np.abs(C).max()
    assert np.linalg.eigvalsh(C).min() > -1e-9 * np.abs(C).max()
    assert vv @ out.f_damping > 0
    # no damping requested → zero force and zero C; beta alone → β × (deformation-rate) stiffness
    z = b.internal_forces(x, v, R, om)
    assert not np.any(z.f_damping)
    assert abs(z.C).max() == 0
    assert np.allclose(b.internal_forces(X, v, eye_R(n + 1), om, beta=1e-3).C.toarray(),
                       1e-3 * b.stiffness_matrix().toarray(), atol=1e-9)


# ---------------------------------------------------------------------------------------------
# Tangent
# ---------------------------------------------------------------------------------------------

def _fd_tangent(b, x, R, h=1e-6):
    nd = 6 * b.n_nodes
    Kfd = np.zeros((nd, nd))
    z = np.zeros_like(x)
    for j in range(nd):
        e = np.zeros(nd)
        e[j] = h
        fp = b.internal_forces(*_xv(apply_increment(x, R, e), z)).f_elastic
        fm = b.internal_forces(*_xv(apply_increment(x, R, -e), z)).f_elastic
        Kfd[:, j] = (fp - fm) / (2 * h)
    return Kfd


def _xv(xR, v):
    return xR[0], v, xR[1]


@pytest.mark.parametrize("scale", [1e-3, 0.2])
def test_tangent_matches_finite_differences(scale):
    rng = np.random.default_rng(5)
    n = 6
    b, X = straight(n)
    X = X + np.c_[np.zeros(n + 1), 0.05 * np.sin(X[:, 0]), 0.02 * X[:, 0] ** 2]  # not straight
    seg = np.c_[np.arange(n), np.arange(1, n + 1)]
    b = CorotationalBeams(X, seg, SEC, E, NU, RHO)
    x, R = random_deformed(b, X, rng, scale)
    K = b.internal_forces(x, np.zeros_like(x), R).K.toarray()
    Kfd = _fd_tangent(b, x, R)
    assert np.abs(K - Kfd).max() < 1e-6 * np.abs(Kfd).max()
    # the elastic force is the gradient of U = ½ p_lᵀ K_l p_l
    p = b.local_deformations(x, R)
    U = lambda xR: 0.5 * np.einsum("ei,eij,ej->", b.local_deformations(*xR), b._K7,
                                   b.local_deformations(*xR))
    g = np.array([(U(apply_increment(x, R, h)) - U(apply_increment(x, R, -h))) / 2e-6
                  for h in 1e-6 * np.eye(6 * b.n_nodes)])
    f = b.internal_forces(x, np.zeros_like(x), R).f_elastic
    assert np.abs(g - f).max() < 1e-6 * np.abs(f).max()
    assert p.shape == (n, 7)
    # material-only tangent: valid at small deformation (error ∝ internal force), not at large
    bm = CorotationalBeams(X, seg, SEC, E, NU, RHO, tangent="material")
    Km = bm.internal_forces(x, np.zeros_like(x), R).K.toarray()
    rel = np.abs(Km - Kfd).max() / np.abs(Kfd).max()
    if scale < 0.01:
        assert rel < 1e-2
    else:
        assert rel > 1e-3


# ---------------------------------------------------------------------------------------------
# Large rotation: pure bending into a circular arc
# ---------------------------------------------------------------------------------------------

def _tip_moment_newton(n, turns, steps):
    """Cantilever along x clamped at node 0, world moment M about +y at the tip (bending in the
    vertical x-z plane, I_y), M = 2π·turns·EI/L.  Newton with the consistent tangent."""
    b, X = straight(n)
    nd = 6 * (n + 1)
    Mt = 2 * np.pi * turns * E * IY / L
    x, R = X.copy(), eye_R(n + 1)
    free = np.arange(6, nd)
    iters = []
    for k in range(1, steps + 1):
        fext = np.zeros(nd)
        fext[6 * n + 4] = Mt * k / steps
        for it in range(30):
            out = b.internal_forces(x, np.zeros_like(x), R)
            r = (fext - out.f_elastic)[free]
            if np.abs(r).max() < 1e-8 * Mt:
                break
            d = np.zeros(nd)
            d[free] = spla.spsolve(out.K.tocsc()[free][:, free], r)
            x, R = apply_increment(x, R, d)
        else:
            raise AssertionError(f"Newton did not converge at step {k}")
        iters.append(it)
    return b, x, R, iters


def test_tip_moment_bends_beam_into_circular_arc():
    rho_c = L / (np.pi / 2)                              # EI/M for a quarter circle
    exact_tip = np.array([rho_c, 0.0, -rho_c])           # +M_y turns x towards −z
    errs = {}
    for n in (10, 20, 40):
        b, x, R, iters = _tip_moment_newton(n, 0.25, 4)
        errs[n] = np.linalg.norm(x[-1] - exact_tip) / L
        assert max(iters) <= 10, iters
        # all nodes on the circle about (0, 0, −ρ) and the tip turned by exactly π/2 about +y
        radius = np.linalg.norm(x - [0.0, 0.0, -rho_c], axis=1)
        assert np.abs(radius / rho_c - 1).max() < 2 * errs[n] + 1e-12
        assert np.allclose(x[:, 1], 0.0, atol=1e-12)
        assert np.allclose(Rotation.from_matrix(R[-1]).as_rotvec(), [0, np.pi / 2, 0], atol=1e-9)
        # pure bending: zero axial force, uniform moment EI·φ/L along the beam
        sf = b.section_forces(x, R)
        assert np.abs(sf[..., 0]).max() < 1e-6 * E * IY / L
        assert np.allclose(np.abs(sf[..., 2]), E * IY * (np.pi / 2) / L, rtol=1e-8)
        assert np.abs(sf[..., [1, 3]]).max() < 1e-9 * E * IY / L
    assert errs[20] < 0.01
    assert errs[10] > errs[20] > errs[40]
    assert 3.5 < errs[20] / errs[40] < 4.5                # chord discretization: O(h²)
    print("quarter-circle tip errors / L:", errs)


def test_full_circle_closes():
    n = 40
    _, x, R, _ = _tip_moment_newton(n, 1.0, 8)
    assert np.linalg.norm(x[-1]) < 1e-9 * L                 # tip back at the root
    assert np.allclose(R[-1], np.eye(3), atol=1e-9)         # and turned by 2π
    # the discrete solution is the regular n-gon of side l0: circumradius l0 / (2 sin(π/n)),
    # which tends to the continuum radius EI/M = L/(2π) as O(h²)
    c = x[:-1].mean(axis=0)
    r_poly = (L / n) / (2 * np.sin(np.pi / n))
    assert np.allclose(np.linalg.norm(x[:-1] - c, axis=1), r_poly, rtol=1e-9)
    assert r_poly / (L / (2 * np.pi)) - 1 < 1.1e-3


# ---------------------------------------------------------------------------------------------
# Mass, stress, volumes, frames
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("lumped", [False, True])
def test_mass(lumped):
    rng = np.random.default_rng(6)
    X = np.cumsum(rng.uniform(0.05, 0.2, size=(15, 3)), axis=0)     # irregular polyline
    seg = np.c_[np.arange(14), np.arange(1, 15)]
    b = CorotationalBeams(X, seg, SEC, E, NU, RHO)
    M = b.mass_matrix(lumped=lumped).toarray()
    length = np.linalg.norm(np.diff(X, axis=0), axis=1).sum()
    for k in range(3):
        u = np.zeros(6 * 15)
        u[k::6] = 1.0
        assert u @ M @ u == pytest.approx(RHO * A * length, rel=1e-13)
        assert np.abs((M @ u)[3::6]).max() == 0 and np.abs((M @ u)[4::6]).max() == 0
    # translational block commutes with any rotation (exact invariance)
    tdofs = np.r_[[np.arange(6 * i, 6 * i + 3) for i in range(15)]].ravel()
    Mt = M[np.ix_(tdofs, tdofs)]
    Q = Rotation.from_rotvec([0.3, 1.2, -0.7]).as_matrix()
    T = np.kron(np.eye(15), Q)
    assert np.abs(T @ Mt @ T.T - Mt).max() < 1e-15 * np.abs(Mt).max()
    if lumped:
        assert np.count_nonzero(Mt - np.diag(np.diag(Mt))) == 0
    # rotary inertia: ρ L/2 per element end, (Iy+Iz, Iy, Iz) about (axis, local y, local z)
    Jb = b.rotary_inertia_body()
    assert np.allclose(M.reshape(15, 6, 15, 6)[np.arange(15), 3:, np.arange(15), 3:], Jb)
    assert np.trace(Jb.sum(axis=0)) == pytest.approx(RHO * length * 2 * (IY + IZ), rel=1e-13)
    bs, _ = straight(4)
    Js = bs.rotary_inertia_body()
    assert np.allclose(Js[0], np.diag(RHO * L / 8 * np.array([IY + IZ, IY, IZ])), rtol=1e-14)
    assert np.allclose(Js[1], 2 * Js[0], rtol=1e-14)


def test_von_mises_cantilever_root():
    n = 20
    b, X = straight(n)
    Nx, Py, Pz, T = 10.0, 0.01, 0.01, 0.01
    f = np.zeros(6 * (n + 1))
    f[6 * n:6 * n + 4] = [Nx, Py, Pz, T]
    u = solve_linear(b, np.arange(6), f).reshape(-1, 6)
    x, R = apply_increment(X, eye_R(n + 1), u)
    vm = b.von_mises(x, R)
    sig = Nx / A + Pz * L * (H / 2) / IY + Py * L * (W / 2) / IZ
    tau = T * SEC.torsion_stress_per_torque
    assert vm[0] == pytest.approx(np.sqrt(sig ** 2 + 3 * tau ** 2), rel=1e-4)
    assert vm.argmax() == 0 and np.all(np.diff(vm) < 0)     # decreasing from the root
    sf = b.section_forces(x, R)
    assert sf[0, 0, 0] == pytest.approx(Nx, rel=1e-4)
    assert abs(sf[0, 0, 1]) == pytest.approx(T, rel=1e-4)
    assert abs(sf[0, 0, 2]) == pytest.approx(Pz * L, rel=1e-4)
    assert abs(sf[0, 0, 3]) == pytest.approx(Py * L, rel=1e-4)
    assert np.abs(b.von_mises(X, eye_R(n + 1))).max() == 0.0
    # round section: bending resultant sqrt(My² + Mz²) at the outer fiber
    bc, Xc = straight(n, section=CircularSection(0.03))
    uc = solve_linear(bc, np.arange(6), f).reshape(-1, 6)
    I = np.pi * 0.03 ** 4 / 4
    sig_c = Nx / (np.pi * 0.03 ** 2) + 0.03 * np.hypot(Py, Pz) * L / I
    tau_c = T * 0.03 / (2 * I)
    assert bc.von_mises(*apply_increment(Xc, eye_R(n + 1), uc))[0] == pytest.approx(
        np.sqrt(sig_c ** 2 + 3 * tau_c ** 2), rel=1e-4)


def test_volumes_frames_and_vertical_segment():
    b, _ = straight(8)
    assert b.element_volumes().sum() == pytest.approx(A * L, rel=1e-14)
    assert np.allclose(b.frames0[0], np.eye(3))                  # x, y = width, z = height
    # sloped beam: local y stays horizontal
    bs, _ = straight(4, direction=(1.0, 1.0, 1.0))
    F = bs.frames0
    assert np.allclose(np.einsum("eji,ejk->eik", F, F), np.eye(3)) and np.allclose(np.linalg.det(F), 1)
    assert np.allclose(F[:, 2, 1], 0.0)
    # vertical segment (parallel to up): another reference vector; both planes still correct
    n = 10
    bv, Xv = straight(n, direction=(0.0, 0.0, 1.0))
    Fv = bv.frames0
    assert np.allclose(np.einsum("eji,ejk->eik", Fv, Fv), np.eye(3))
    assert np.allclose(np.linalg.det(Fv), 1.0)
    P = 5.0
    tip = []
    for k in range(2):
        f = np.zeros(6 * (n + 1))
        f[6 * n + k] = P
        tip.append(solve_linear(bv, np.arange(6), f)[6 * n + k])
    # a load along world axis k bends with I_z if it lies along local y (width), else with I_y
    for k in range(2):
        along_y = abs(Fv[0][k, 1]) > 0.99
        assert along_y or abs(Fv[0][k, 2]) > 0.99
        I = IZ if along_y else IY
        assert tip[k] == pytest.approx(P * L ** 3 / (3 * E * I), rel=1e-6)
    assert not np.isclose(tip[0], tip[1], rtol=0.1)               # the two planes differ


def test_internal_forces_contract():
    n = 5
    b, X = straight(n)
    out = b.internal_forces(X, np.zeros_like(X))            # R, omega default to identity, zero
    assert isinstance(out, InternalForces)
    assert b.dofs_per_node == 6 and b.n_nodes == n + 1 and b.n_elements == n
    for arr in (out.f_elastic, out.f_damping):
        assert arr.shape == (6 * (n + 1),)
    for mat in (out.K, out.C, b.mass_matrix(), b.mass_matrix(True), b.stiffness_matrix()):
        assert mat.shape == (6 * (n + 1),) * 2 and mat.format == "csr"
    assert b.von_mises(X).shape == (n,) and b.element_volumes().shape == (n,)
    with pytest.raises(ValueError, match="x: expected shape"):
        b.internal_forces(X[:-1], X[:-1])
    with pytest.raises(ValueError, match="R: expected shape"):
        b.internal_forces(X, X, np.eye(3))


# ---------------------------------------------------------------------------------------------
# Input validation
# ---------------------------------------------------------------------------------------------

def test_bad_input():
    X = np.c_[np.linspace(0, 1, 5), np.zeros(5), np.zeros(5)]
    seg = np.c_[np.arange(4), np.arange(1, 5)]
    ok = dict(section=SEC, young=E, poisson=NU, density=RHO)

    def make(X=X, seg=seg, **kw):
        return CorotationalBeams(X, seg, **{**ok, **kw})

    X_dup = X.copy()
    X_dup[4] = X_dup[3]
    with pytest.raises(ValueError, match="segment 3: zero length"):
        make(X=X_dup)
    with pytest.raises(ValueError, match="segment 1: zero length"):
        make(seg=np.array([[0, 1], [2, 2], [1, 2], [2, 3], [3, 4]]))
    with pytest.raises(ValueError, match="segment 0: node index out of range"):
        make(seg=np.array([[0, 5], [1, 2], [2, 3], [3, 4], [0, 1]]))
    for E_bad in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="young"):
            make(young=E_bad)
    for nu_bad in (0.5, 0.7, -1.0, -2.0):
        with pytest.raises(ValueError, match="poisson"):
            make(poisson=nu_bad)
    for rho_bad in (0.0, -5.0):
        with pytest.raises(ValueError, match="density"):
            make(density=rho_bad)
    with pytest.raises(ValueError, match="section width"):
        RectangularSection(0.0, 0.05)
    with pytest.raises(ValueError, match="section height"):
        RectangularSection(0.1, -0.05)
    with pytest.raises(ValueError, match="section outer radius"):
        CircularSection(0.0)
    with pytest.raises(ValueError, match="section inner radius"):
        TubeSection(0.05, 0.05)
    with pytest.raises(ValueError, match="node 4: not connected"):
        make(seg=seg[:3])
    with pytest.raises(ValueError, match="up"):
        make(up=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="segments"):
        make(seg=np.arange(4))
    with pytest.raises(ValueError, match="nodes0"):
        make(X=X[:, :2])
    make(poisson=-0.99)
    make(poisson=0.499)
    make(up=(1.0, 0.0, 0.0))        # every segment parallel to up: handled, no error
