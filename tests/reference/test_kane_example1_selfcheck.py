"""Self-checks of the independent Kane reference model (tests/reference/kane_example1.py)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from . import kane_example1 as ke

P = ke.PARAMS
I_D = P["m_w"] * P["r"] ** 2 / 4          # wheel diametral inertia (steering axis)
WHEELBASE = P["l1"][0] - P["l2"][0]       # 0.24 m
REAR_X = P["l2"][0]                       # rear axle at x_B = -0.08


def _run(q0, u0, tau_d=0.0, tau_s=0.0, T=20.0, n=2001, work=False):
    """Integrate [q, u_ind] (+ optional injected work) with DOP853, rtol 1e-12."""
    f = ke.make_ode(tau_d, tau_s)
    cd, cs = callable(tau_d), callable(tau_s)

    if work:
        def g(t, z):
            s = z[:9]
            a = tau_d(t, s) if cd else tau_d
            b = tau_s(t, s) if cs else tau_s
            return np.concatenate([f(t, s), [a * s[7] + b * s[8], b]])
        z0 = np.concatenate([q0, u0, [0.0, 0.0]])
        fun = g
    else:
        z0 = np.concatenate([q0, u0])
        fun = f
    t_eval = np.linspace(0.0, T, n)
    sol = solve_ivp(fun, (0.0, T), z0, method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=t_eval)
    assert sol.success, sol.message
    return sol


def _energy_and_constraints(sol):
    E, C = [], []
    for z in sol.y.T:
        q, u = z[:7], z[7:9]
        qd = ke.dependent_qdot(q, u)
        E.append(ke.kinetic_energy(q, qd))
        C.append(ke.constraint_residuals(q, qd))
    return np.array(E), np.array(C)


def _fit_circle(xy):
    """Algebraic (Kasa) least-squares circle fit -> (centre, radius, max radial residual)."""
    x, y = xy
    A = np.column_stack([x, y, np.ones_like(x)])
    b = x ** 2 + y ** 2
    c, *_ = np.linalg.lstsq(A, b, rcond=None)
    xc, yc = c[0] / 2, c[1] / 2
    R = math.sqrt(c[2] + xc ** 2 + yc ** 2)
    res = np.abs(np.hypot(x - xc, y - yc) - R).max()
    return np.array([xc, yc]), R, res


def test_build_info_and_api():
    assert ke.BUILD_INFO["cache_file"].endswith(".py")
    q = np.array([0.3, -0.2, 0.7, 0.4, 0.1, 0.2, 0.3])
    qd, ud, qdd = ke.rhs(q, np.array([2.0, 0.5]), 1.0, 0.2)
    assert qd.shape == (7,) and ud.shape == (2,) and qdd.shape == (7,)
    assert np.allclose(qd[[4, 3]], [2.0, 0.5])
    assert np.allclose(qdd[[4, 3]], ud)


def test_kinematics_by_hand():
    """Dependent speeds vs. hand ICR kinematics: front contact speed r*w1 along F.x."""
    r = P["r"]
    for phi in (-1.3, -0.4, 0.0, 0.25, 1.0, math.pi / 2):
        th, w1 = 0.9, 1.7
        qd = ke.dependent_qdot([0, 0, th, phi, 0, 0, 0], [w1, 0.0])
        thd = r * w1 * math.sin(phi) / WHEELBASE
        vx_b = r * w1 * math.cos(phi)          # forward speed of the rear axle and of C
        vy_b = thd * (0.0 - REAR_X)            # C lies 0.08 ahead of the rear axle
        assert qd[2] == pytest.approx(thd, abs=1e-14)
        assert qd[0] == pytest.approx(vx_b * math.cos(th) - vy_b * math.sin(th), abs=1e-14)
        assert qd[1] == pytest.approx(vx_b * math.sin(th) + vy_b * math.cos(th), abs=1e-14)
        for j, ly in ((5, P["l2"][1]), (6, P["l3"][1])):
            assert qd[j] == pytest.approx((vx_b - thd * ly) / r, abs=1e-14)


def test_closed_form_matches_kane_full_system_and_constraints():
    rng = np.random.default_rng(1)
    for _ in range(200):
        q = rng.uniform(-3, 3, 7)
        u = rng.uniform(-5, 5, 2)
        td, ts = rng.uniform(-3, 3, 2)
        a = ke.rhs(q, u, td, ts)
        b = ke.rhs_linsolve(q, u, td, ts)
        for x, y in zip(a, b):
            assert np.allclose(x, y, rtol=1e-12, atol=1e-12)
        assert np.abs(ke.constraint_residuals(q, a[0])).max() < 1e-13
        # KE = 1/2 u_ind^T M_r u_ind
        assert ke.kinetic_energy(q, a[0]) == pytest.approx(0.5 * u @ ke.reduced_mass_matrix(q) @ u,
                                                           rel=1e-13)


def test_qddot_is_time_derivative_of_qdot():
    """Dependent second derivatives = d/dt of the constraint-consistent qdot."""
    rng = np.random.default_rng(2)
    h = 1e-5
    for _ in range(50):
        q = rng.uniform(-3, 3, 7)
        u = rng.uniform(-5, 5, 2)
        td, ts = rng.uniform(-3, 3, 2)
        qd, ud, qdd = ke.rhs(q, u, td, ts)
        fd = (ke.dependent_qdot(q + h * qd, u + h * ud)
              - ke.dependent_qdot(q - h * qd, u - h * ud)) / (2 * h)
        assert np.allclose(fd, qdd, rtol=1e-7, atol=1e-7)


@pytest.mark.parametrize("phi", [0.3, -0.6, 1.2])
def test_constant_steer_energy_circle_constraints(phi):
    """(a) KE conserved, (b) circle radius from ICR geometry, (c) 6 constraints ~ 0."""
    w1 = 2.0
    q0 = np.array([0.5, -1.0, 0.4, phi, 0.0, 0.0, 0.0])
    sol = _run(q0, np.array([w1, 0.0]))
    E, C = _energy_and_constraints(sol)
    # (a)
    assert np.abs(E / E[0] - 1).max() < 1e-10
    # phi stays fixed and w1 constant (steady turning is an exact solution with tau = 0)
    assert np.abs(sol.y[3] - phi).max() < 1e-10
    assert np.abs(sol.y[8]).max() < 1e-10
    assert np.abs(sol.y[7] - w1).max() < 1e-10
    # (b) ICR on the rear axle line x_B = -0.08, at y_B = L / tan(phi)
    y_icr = WHEELBASE / math.tan(phi)
    R_pred = math.hypot(REAR_X, y_icr)
    centre, R_fit, res = _fit_circle(sol.y[:2])
    assert R_fit == pytest.approx(R_pred, rel=1e-9)
    assert res < 1e-9
    th0 = q0[2]
    icr_world = q0[:2] + np.array([[math.cos(th0), -math.sin(th0)],
                                   [math.sin(th0), math.cos(th0)]]) @ np.array([REAR_X, y_icr])
    assert np.allclose(centre, icr_world, atol=1e-9)
    thd = P["r"] * w1 * math.sin(phi) / WHEELBASE
    assert np.allclose(sol.y[2], th0 + thd * sol.t, atol=1e-9)
    # (c)
    assert np.abs(C).max() < 1e-11


def test_free_motion_with_steering_rate_conserves_energy():
    q0 = np.array([0.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0])
    sol = _run(q0, np.array([3.0, 0.8]))
    E, C = _energy_and_constraints(sol)
    assert np.abs(E / E[0] - 1).max() < 1e-10
    assert np.abs(C).max() < 1e-10
    # tau_s = 0: absolute yaw rate of the front wheel (thetadot + phidot) is conserved
    w_abs = np.array([ke.dependent_qdot(z[:7], z[7:9])[2] + z[8] for z in sol.y.T])
    assert np.abs(w_abs - w_abs[0]).max() < 1e-10


def test_work_energy_and_steering_axis_momentum_with_inputs():
    tau_d = lambda t, s: 0.8 * math.sin(0.7 * t) - 0.3 * s[7]          # noqa: E731
    tau_s = lambda t, s: 0.05 * math.cos(1.3 * t) - 0.2 * s[3] - 0.02 * s[8]  # noqa: E731
    q0 = np.array([0.0, 0.0, 0.3, 0.1, 0.0, 0.0, 0.0])
    sol = _run(q0, np.array([1.0, 0.0]), tau_d, tau_s, work=True)
    E, C = _energy_and_constraints(sol)
    Wk, Ls = sol.y[9], sol.y[10]
    scale = max(E.max(), 1e-3)
    assert np.abs(E - E[0] - Wk).max() / scale < 1e-10          # dKE/dt = tau_d w1 + tau_s phidot
    assert np.abs(C).max() < 1e-10
    w_abs = np.array([ke.dependent_qdot(z[:7], z[7:9])[2] + z[8] for z in sol.y.T])
    assert np.abs(I_D * (w_abs - w_abs[0]) - Ls).max() < 1e-12  # I_d (thd+phid)' = tau_s
    # integrated rear-axle kinematics (right wheel is outer in a left turn):
    # r (s2 - s3) = (l3y - l2y) (theta - theta0)
    track = P["l3"][1] - P["l2"][1]
    assert np.abs(P["r"] * (sol.y[5] - sol.y[6]) - track * (sol.y[2] - q0[2])).max() < 1e-10


def _lagrange_multiplier_qddot(q, qd, tau_d, tau_s):
    """Hand-written Lagrange-d'Alembert check (numpy only, no sympy, no Kane).

    KE in (q, qdot): the wheel centres' centroid coincides with C (sum l_j = 0), so
    M is constant: diag(m, m) for x, y; [[J, I_d], [I_d, I_d]] for (theta, phi);
    I_s for each spin.  M qdd = Q + A^T lam,  A qdd = -Adot qd  (5 constraints).
    """
    r, mw, mv = P["r"], P["m_w"], P["m_v"]
    Id, Is = mw * r**2 / 4, mw * r**2 / 2
    ls = [P["l1"], P["l2"], P["l3"]]
    J = P["I_z"] + sum(mw * (lx**2 + ly**2) for lx, ly in ls) + 3 * Id
    M = np.diag([mv + 3 * mw, mv + 3 * mw, J, Id, Is, Is, Is])
    M[2, 3] = M[3, 2] = Id
    th, ph = q[2], q[3]
    thd, phd = qd[2], qd[3]
    rows, drows = [], []
    for j, (lx, ly) in enumerate(ls):
        pj, pjd = (ph, phd) if j == 0 else (0.0, 0.0)
        a, ad = th + pj, thd + pjd
        # longitudinal: x_w . v_contact = 0
        row = np.zeros(7); drow = np.zeros(7)
        row[:3] = [math.cos(a), math.sin(a), -ly * math.cos(pj) + lx * math.sin(pj)]
        drow[:3] = [-math.sin(a) * ad, math.cos(a) * ad, (ly * math.sin(pj) + lx * math.cos(pj)) * pjd]
        row[4 + j] = -r
        rows.append(row); drows.append(drow)
        if j < 2:  # lateral (rear-left lateral == rear-right lateral, dropped)
            row = np.zeros(7); drow = np.zeros(7)
            row[:3] = [-math.sin(a), math.cos(a), ly * math.sin(pj) + lx * math.cos(pj)]
            drow[:3] = [-math.cos(a) * ad, -math.sin(a) * ad, (ly * math.cos(pj) - lx * math.sin(pj)) * pjd]
            rows.append(row); drows.append(drow)
    A, Ad = np.array(rows), np.array(drows)
    Q = np.zeros(7); Q[4] = tau_d; Q[3] = tau_s
    K = np.block([[M, -A.T], [A, np.zeros((5, 5))]])
    rhs_ = np.concatenate([Q, -Ad @ qd])
    return np.linalg.solve(K, rhs_)[:7]


def test_matches_hand_lagrange_multiplier_formulation():
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.uniform(-3, 3, 7)
        u = rng.uniform(-5, 5, 2)
        td, ts = rng.uniform(-3, 3, 2)
        qd, ud, qdd = ke.rhs(q, u, td, ts)
        ref = _lagrange_multiplier_qddot(q, qd, td, ts)
        assert np.allclose(qdd, ref, rtol=1e-10, atol=1e-10)
