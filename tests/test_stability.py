"""Stability margins (Tanner 2001 §5): wheel normal forces against statics, and the three tip-over
measures (minimum normal force, force-angle measure, ZMP margin) reaching zero at the same load position."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from conftest import build
from mm_controller.stability import (ERROR, OK, WARN, force_angle_measure, polygon_margin, stability_margins,
                                     support_polygon)
from mm_dynamics.dynamics import actuator_names
from mm_dynamics.state import evaluated


def _q_pin(mm, q):
    return evaluated(mm, q, np.zeros(mm.n_eta)).q_pin


def _at_rest(mm, q):
    """The robot's data at q, at rest."""
    return evaluated(mm, q, np.zeros(mm.n_eta))


@pytest.fixture(scope="module")
def carrier():
    mm = build("field_carrier")
    q = mm.neutral_seed()
    qp = _q_pin(mm, q)
    data = mm.model.createData()
    pin.forwardKinematics(mm.model, data, qp)
    pin.updateFramePlacements(mm.model, data)
    p_ee = data.oMf[mm.ee_frame].translation.copy()
    return mm, q, p_ee


def _point_load(p_ee, p, P):
    """End-effector wrench equivalent to a vertical load P [N] at point p (moment about the ee point)."""
    F = np.array([0.0, 0.0, -P])
    return np.concatenate([F, np.cross(p - p_ee, F)])


def _statics(mm, q, p, P):
    """Normal forces of the 3-wheel platform from ΣF_z and the two horizontal moment balances, with the
    robot's weight at its mass center (summed link by link) and the point load P at p."""
    model = mm.model
    data = model.createData()
    qp = _q_pin(mm, q)
    pin.forwardKinematics(model, data, qp)
    pin.updateFramePlacements(model, data)
    m_tot, mc = 0.0, np.zeros(3)
    for i in range(1, model.njoints):
        Y = model.inertias[i]
        m_tot += Y.mass
        mc += Y.mass * (data.oMi[i].act(Y.lever))
    c = mc / m_tot
    g = 9.81
    pts = np.array([data.oMf[w.center_frame].translation - [0, 0, w.spec.radius] for w in mm.wheels])
    A = np.vstack([np.ones(3), pts[:, 0], pts[:, 1]])
    b = np.array([m_tot * g + P, m_tot * g * c[0] + P * p[0], m_tot * g * c[1] + P * p[1]])
    return np.linalg.solve(A, b)


def _margins(mm, q, W):
    z = np.zeros(mm.n_eta)
    return stability_margins(mm, _at_rest(mm, q), z, np.zeros(len(actuator_names(mm))), W, braked=True)


@pytest.mark.parametrize("p,P", [((0.3, 0.0, 1.0), 100.0), ((0.2, -0.4, 0.9), 300.0), ((-0.5, 0.6, 1.2), 50.0)])
def test_normal_forces_equal_statics(carrier, p, P):
    mm, q, p_ee = carrier
    rep = _margins(mm, q, _point_load(p_ee, np.array(p), P))
    N = _statics(mm, q, np.array(p), P)
    assert np.allclose(rep.normal, N, rtol=1e-6, atol=1e-6 * N.sum())
    assert rep.tangential.max() < 1e-6 * N.sum()  # vertical loads at rest: no horizontal ground force
    assert rep.level == OK


def _crossing(f, lo, hi, tol=1e-10):
    flo = f(lo)
    assert (flo > 0) != (f(hi) > 0), "no sign change in the bracket"
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (f(mid) > 0) == (flo > 0):
            lo, flo = mid, f(mid)
        else:
            hi = mid
        if hi - lo < tol:
            break
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("direction", [(0.0, -1.0), (1.0, 0.3), (-1.0, 0.5)])
def test_tipover_measures_cross_zero_at_the_same_load_position(carrier, direction):
    """Sweep a 300 N load outwards: the minimum normal force, the force-angle measure and the ZMP margin
    change sign at one position (to 1e-6 m), and the statics say where."""
    mm, q, p_ee = carrier
    d = np.array([*direction, 0.0]) / np.hypot(*direction)
    p0 = np.array([0.1, 0.0, 1.0])

    def at(s):
        return _margins(mm, q, _point_load(p_ee, p0 + s * d, 300.0))

    s_normal = _crossing(lambda s: at(s).min_normal, 0.0, 6.0)
    s_alpha = _crossing(lambda s: at(s).force_angle, 0.0, 6.0)
    s_zmp = _crossing(lambda s: at(s).zmp_margin, 0.0, 6.0)
    s_statics = _crossing(lambda s: _statics(mm, q, p0 + s * d, 300.0).min(), 0.0, 6.0)
    for s in (s_normal, s_alpha, s_zmp):
        assert abs(s - s_statics) < 1e-6, (s_normal, s_alpha, s_zmp, s_statics)
    beyond = at(s_statics + 0.05)
    assert beyond.level == ERROR and any("tipping" in m for m in beyond.messages)


def test_moment_term_of_the_force_angle_measure(carrier):
    """A pure end-effector moment about the platform's x axis tips it sideways: the force-angle measure
    (through its moment term) and the minimum normal force reach zero at the same moment magnitude."""
    mm, q, _ = carrier

    def at(M):
        return _margins(mm, q, np.array([0.0, 0.0, 0.0, M, 0.0, 0.0]))

    M_n = _crossing(lambda M: at(M).min_normal, 0.0, 5000.0, 1e-8)
    M_a = _crossing(lambda M: at(M).force_angle, 0.0, 5000.0, 1e-8)
    assert 10.0 < M_n < 5000.0
    assert abs(M_a - M_n) < 1e-6 * M_n


def test_warn_and_error_levels(carrier):
    mm, q, p_ee = carrier
    static = _margins(mm, q, None)
    z = np.zeros(mm.n_eta)
    u = np.zeros(len(actuator_names(mm)))

    def level(s):
        W = _point_load(p_ee, np.array([0.1, -s, 1.0]), 300.0)
        return stability_margins(mm, _at_rest(mm, q), z, u, W, static=static, braked=True)

    assert level(0.0).level == OK
    # find where the normal margin drops below 25 % of its static value: WARN there, ERROR past tipping
    s_warn = _crossing(lambda s: level(s).level < WARN and 1.0 or -1.0, 0.0, 2.0, 1e-6)
    rep = level(s_warn + 1e-3)
    assert rep.level == WARN and "low" in rep.messages[0]
    assert level(2.0).level == ERROR


def test_polygon_helpers():
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 0]], float)
    order = support_polygon(pts)
    assert sorted(order.tolist()) == [0, 1, 2, 3]  # the interior point is not a vertex
    poly = pts[order, :2]
    assert polygon_margin(poly, np.array([0.5, 0.5])) == pytest.approx(0.5)
    assert polygon_margin(poly, np.array([1.5, 0.5])) == pytest.approx(-0.5)
    # gravity alone over the middle of a unit square from 1 m up: θ = atan(0.5 / 1) on every axis
    alpha, theta = force_angle_measure(pts[order], np.array([0.5, 0.5, 1.0]), np.array([0, 0, -10.0]), np.zeros(3))
    assert np.allclose(theta, np.arctan(0.5)) and alpha == pytest.approx(10 * np.arctan(0.5))


def test_normal_force_sensitivity_matches_finite_differences(carrier):
    from mm_controller.stability import normal_force_sensitivity
    from mm_dynamics.dynamics import wheel_ground_reactions

    mm, q, p_ee = carrier
    z = np.zeros(mm.n_eta)
    u = np.zeros(len(actuator_names(mm)))
    W0 = np.array([3.0, -20.0, -150.0, 4.0, -2.0, 1.0])
    gr = wheel_ground_reactions(mm, _at_rest(mm, q), z, u, W0, braked=True)
    D = normal_force_sensitivity(gr)
    h = 1.0
    for i in range(6):
        dW = np.zeros(6)
        dW[i] = h
        fd = (wheel_ground_reactions(mm, _at_rest(mm, q), z, u, W0 + dW, braked=True).normal
              - wheel_ground_reactions(mm, _at_rest(mm, q), z, u, W0 - dW, braked=True).normal) / (2 * h)
        assert np.allclose(D[:, i], fd, atol=1e-9), (i, D[:, i], fd)
