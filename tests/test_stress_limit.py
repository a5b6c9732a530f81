"""The object's stress linearized in the grasp wrenches (mm_object_fem.limits.StressSensitivity) and its
constraint in the distribution QP (object utilization ≤ 1, von Mises part)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG


def _held(name: str, pose=None):
    """The object placed at ``pose``, its static state held at the grasp points, and its sensitivity."""
    from mm_object_fem.config import load_object_spec
    from mm_object_fem.dynamics import GeneralizedAlpha, GraspMotion
    from mm_object_fem.grasp import condensed_at_grasps
    from mm_object_fem.limits import StressSensitivity
    from mm_object_fem.model import build_object

    obj = build_object(load_object_spec(CONFIG / "objects" / f"{name}.yaml"), pose)
    names = [g.name for g in obj.spec.grasps]
    ga = GeneralizedAlpha(obj, 0.005, grasped=tuple(names))
    frames = {g: GraspMotion(obj.grasp_points[g], np.eye(3), *(np.zeros(3),) * 4) for g in names}
    s0, G0 = ga.static_state(frames)
    S = StressSensitivity.at_reference(obj, condensed_at_grasps(obj), names, s0.x, s0.R, np.concatenate([G0[g] for g in names]))
    return obj, ga, names, S


def _yaw(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_beam_tension_and_bending_pair_match_beam_theory():
    """Self-equilibrated grasp wrenches on the placed beam (axis along world y): a tension T between the
    grasps gives N = T in every element between them and nothing in the overhangs; an opposite pair of
    moments M about the vertical gives M_z = M uniform between them (statics of a beam, no FE involved)."""
    obj, _, _, S = _held("polymer_beam", (_yaw(np.pi / 2), np.array([0.8, 0.0, 0.9])))
    mid = obj.nodes0[obj.cells].mean(axis=1)[:, 1]            # element centers along the beam axis (world y)
    between = np.abs(mid) < 0.6
    axis = np.array([0.0, 1.0, 0.0])
    dG = np.zeros(12)
    dG[0:3], dG[6:9] = -100.0 * axis, 100.0 * axis             # left grasp pulls towards −y, right towards +y
    dN = (S.L @ dG)[:, [0, 4]]                                 # N at both element ends
    assert np.allclose(dN[between], 100.0, atol=1e-4) and np.allclose(dN[~between], 0.0, atol=1e-4)
    dG = np.zeros(12)
    dG[5], dG[11] = 20.0, -20.0                                # moments about world z at the two grasps
    ds = S.L @ dG
    Mz = ds[:, [3, 7]]
    assert np.allclose(np.abs(Mz[between]), 20.0, rtol=1e-4) and np.allclose(Mz[~between], 0.0, atol=1e-3)
    assert np.all(Mz[between] < 0) or np.all(Mz[between] > 0)   # one sign: uniform bending
    assert np.abs(ds[:, [0, 1, 2, 4, 5, 6]]).max() < 1e-3 * 20.0   # nothing else (to the sag's coupling)


@pytest.mark.parametrize("name", ["polymer_beam", "bale_team"])
def test_predicted_stress_matches_a_static_fe_solve(name):
    """Move the grasp frames (pull apart, twist one about the vertical), solve the full co-rotational FE
    statics with gravity, and compare its stress measures with the model's prediction from the grasp wrenches
    that solve returns: the linear quasi-static model agrees to 0.5 % of the largest change (measured 0.18 %
    for the beam: the twisted grasp turns the overhang's weight, θ × weight ≈ 0.08 N of axial force, a
    geometric effect outside the linear model)."""
    from mm_object_fem.dynamics import GraspMotion

    obj, ga, names, S = _held(name)
    c = np.mean([obj.grasp_points[g] for g in names], axis=0)
    scale = 2e-5 if name == "polymer_beam" else 2e-3          # [m]: ~100 N of tension in either object
    frames = {}
    for k, g in enumerate(names):
        p = obj.grasp_points[g]
        out = (p - c) / np.linalg.norm(p - c)
        Rg = _yaw(0.004 if k == 0 else 0.0)
        frames[g] = GraspMotion(p + scale * out, Rg, *(np.zeros(3),) * 4)
    s1, G1 = ga.static_state(frames)
    measured = obj.group.stress_measures(s1.x, s1.R)
    predicted = S.measures_at(np.concatenate([G1[g] for g in names]), np.eye(3))
    change = np.abs(measured - S.s_ref).max()
    assert change > 10 * np.abs(S.s_ref).max() * 1e-3          # a real change, not round-off
    assert np.abs(predicted - measured).max() <= 5e-3 * change, np.abs(predicted - measured).max() / change
    vm = obj.group.von_mises(s1.x, s1.R)
    assert np.allclose(obj.group.von_mises_of(predicted), vm, rtol=5e-3, atol=5e-3 * vm.max())


def test_linearization_follows_the_object_turning():
    """The model works in the reference axes: the same wrenches expressed on the object turned by 90° about
    the vertical give the same stress, and the gradient is the directional derivative (central differences)."""
    obj, _, names, S = _held("polymer_beam")
    rng = np.random.default_rng(3)
    G = S.G_ref + rng.normal(0.0, 5.0, S.G_ref.size)
    Ro = _yaw(np.pi / 2)
    G_world = np.kron(np.eye(4), Ro) @ G
    vm_ref, A_ref = S.linearized(G, np.eye(3))
    vm_rot, A_rot = S.linearized(G_world, Ro)
    assert np.allclose(vm_rot, vm_ref, rtol=1e-12)
    d = rng.normal(0.0, 1.0, G.size)
    h = 1e-3
    fd = (obj.group.von_mises_of(S.measures_at(G_world + h * d, Ro))
          - obj.group.von_mises_of(S.measures_at(G_world - h * d, Ro))) / (2 * h)
    assert np.allclose(A_rot @ d, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_distribution_qp_keeps_the_linearized_stress():
    """A nominal distribution with a bending moment pair that overstresses the beam.  The QP meets the
    linearized bound vm + A (G − G_lin) ≤ limit (active) while delivering the net wrench; re-linearized at
    its own solution (what the controller does at every control step), the model's actual von Mises converges
    to the limit from one side within a few iterations (the stress is convex in G: the tangent under-estimates
    it at first, in particular where a component is still zero)."""
    from mm_controller.force_distribution import StressLimits, distribute, object_wrench_map

    obj, _, names, S = _held("polymer_beam")
    P = np.array([obj.grasp_points[g] for g in names])
    A = object_wrench_map(P, P.mean(axis=0))
    G_nom = S.G_ref.copy()
    G_nom[5], G_nom[11] = 60.0, -60.0                          # 60 N m pair about z: no net wrench
    limit = 0.95 * S.limit
    true_vm = lambda G: obj.group.von_mises_of(S.measures_at(G, np.eye(3))).max()  # noqa: E731
    assert true_vm(G_nom) > limit                               # the nominal one violates it
    off = distribute(A, A @ G_nom, G_nom, [], None, enabled={"stress": False},
                     stress=StressLimits(*S.linearized(G_nom, np.eye(3)), G_nom, limit))
    assert np.allclose(off.G, G_nom, atol=1e-6)
    G = G_nom.copy()
    for it in range(8):
        vm, Ag = S.linearized(G, np.eye(3))
        sol = distribute(A, A @ G_nom, G_nom, [], None, stress=StressLimits(vm, Ag, G, limit))
        assert (vm + Ag @ (sol.G - G)).max() <= limit * (1 + 1e-6) and sol.active["stress"]
        assert np.allclose(A @ sol.G, A @ G_nom, atol=1e-3)               # soft tracking: ~1e-4 N off
        G = sol.G
    assert true_vm(G) == pytest.approx(limit, rel=1e-3)
    assert abs(G[5]) < 60.0                                      # the moment pair was cut back


@pytest.mark.parametrize("kind", ["rectangle", "tube", "tet"])
def test_closed_form_von_mises_gradient_matches_central_differences(kind):
    """∂vm/∂(stress measures) of ``von_mises_gradient`` (the QP's stress rows) against central differences of
    ``von_mises_of`` at random measures, both end sections of a beam competing, and at exact zeros (a kink:
    the closed form gives the central difference there, 0)."""
    from mm_object_fem.elements.beam import CorotationalBeams
    from mm_object_fem.elements.sections import RectangularSection, TubeSection
    from mm_object_fem.elements.tet import CorotationalTets

    rng = np.random.default_rng(11)
    if kind == "tet":
        nodes = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
        group = CorotationalTets(nodes, np.array([[0, 1, 2, 3]]), 1e7, 0.3, 500.0)
        s = rng.normal(0.0, 1e5, (200, 6))
        s[0] = 0.0
    else:
        section = RectangularSection(0.06, 0.04) if kind == "rectangle" else TubeSection(0.03, 0.02)
        group = CorotationalBeams(np.array([[0.0, 0, 0], [1, 0, 0]]), np.array([[0, 1]]), section, 2e9, 0.35, 1200.0)
        s = rng.normal(0.0, [200.0, 5.0, 20.0, 20.0, 200.0, 5.0, 20.0, 20.0], (200, 8))
        s[0, :4] = 0.0          # end a: N = T = M = 0
        s[1, [0, 1, 2]] = 0.0   # end a: a kink in N, T and M_y
    vm, grad = group.von_mises_gradient(s)
    assert np.array_equal(vm, group.von_mises_of(s))
    h = 1e-6 * np.abs(s).max(axis=0)
    fd = np.empty_like(s)
    for i in range(s.shape[1]):
        e = np.zeros(s.shape[1])
        e[i] = h[i]
        fd[:, i] = (group.von_mises_of(s + e) - group.von_mises_of(s - e)) / (2.0 * h[i])
    assert np.allclose(grad, fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())
