"""Co-rotational linear tetrahedra (mm_object_fem.elements.tet) and the mesh generators.

What each test pins down (numbers quoted are what the current implementation gives):

* patch test: a uniform strain on a perturbed (irregular) mesh gives zero force at every
  interior node and the exact σ = λ tr(ε) I + 2με in every tet, also after a 90° rotation
  and a 10 m translation of the strained body (world stress R σ Rᵀ);
* rigid motion: 90° rotation about a skew axis + 10 m translation of the stress-free mesh
  gives max|f_elastic| / f_scale ≈ 2e-11 (asserted < 1e-10; f_scale = largest nodal force of
  a 1e-3 strain; the floor is the rounding of the 10 m input coordinates, ulp(10 m)/h ≈ 2e-14
  strain); drift and rigid spin (of the stress-free *and* of a pre-strained body) give no
  damping force (≈ 1e-17 relative), a vibration is damped;
* objectivity: rotating a deformed state rotates f_elastic, f_damping, K, C and the stress;
* f_elastic = ∂W/∂x of ``strain_energy`` (finite differences, 1e-6); W is rigid-motion invariant;
* mass: consistent and lumped totals = ρV (1e-12) per direction, invariant under rigid
  motion, and the consistent mass integrates the rigid-spin kinetic energy exactly;
* tangent K = R Kₑ Rᵀ vs central finite differences: exact (≤ 1e-6) at any rigidly moved
  stress-free state; at strain ε the omitted ∂R term makes the mismatch O(ε) — asserted
  < 1e-5 at ε = 1e-6 and shown to grow ∝ ε;
* free-free beam: first bending frequency converges with refinement (log-log slope 1.76,
  pre-asymptotic, rising toward 2) and is within 3% (1.75%) of Timoshenko theory (Cowper κ)
  on the finest mesh; the 3D results alone extrapolate to Timoshenko within 0.1%;
* bad input: inverted / degenerate tets, ν = 0.5 or −1, E = 0, ρ < 0, bad node index,
  disconnected mesh raise ValueError naming the item.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.sparse.linalg as sla
from scipy.linalg import polar
from scipy.optimize import brentq

from mm_object_fem.elements.base import InternalForces
from mm_object_fem.elements.tet import CorotationalTets
from mm_object_fem.meshes import (beam_line, boundary_faces, box_tets, check_connected, cylinder_tets,
                                  signed_volumes)

E_YOUNG, NU, RHO = 2.0e9, 0.3, 1100.0          # a stiff polymer
LAM = E_YOUNG * NU / ((1 + NU) * (1 - 2 * NU))
MU = E_YOUNG / (2 * (1 + NU))
SIZE = (1.2, 0.8, 0.6)


def rotation(axis, angle):
    """Rotation matrix about ``axis`` by ``angle`` [rad] (Rodrigues), written out independently."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx


Q90 = rotation([1.0, 2.0, -0.7], np.pi / 2)
SHIFT = np.array([10.0, -3.0, 2.5])


def hooke(eps):
    return LAM * np.trace(eps) * np.eye(3) + 2 * MU * eps


def von_mises_of(s):
    dev = s - np.trace(s) / 3 * np.eye(3)
    return np.sqrt(1.5 * np.sum(dev * dev))


@pytest.fixture(scope="module")
def perturbed_box():
    """Box mesh with randomly moved interior nodes (irregular tets), and its interior mask."""
    X, T = box_tets(SIZE, (5, 4, 3))
    lo, hi = X.min(0), X.max(0)
    interior = np.all((X > lo + 1e-9) & (X < hi - 1e-9), axis=1)
    h = np.array(SIZE) / np.array([5, 4, 3])
    rng = np.random.default_rng(7)
    X = X.copy()
    X[interior] += 0.25 * h * rng.uniform(-1, 1, size=(interior.sum(), 3))
    assert signed_volumes(X, T).min() > 0
    return X, T, interior


@pytest.fixture(scope="module")
def body(perturbed_box):
    X, T, interior = perturbed_box
    return CorotationalTets(X, T, E_YOUNG, NU, RHO)


def strain_force_scale(body, eps_size=1e-3):
    """Largest nodal force [N] of a 1e-3 uniform strain: the 'typical force' of the mesh."""
    eps = eps_size * np.diag([1.0, -0.5, 0.3])
    return np.abs(body.internal_forces(body.nodes0 + body.nodes0 @ eps.T, None).f_elastic).max()


# ---------------------------------------------------------------------------- patch test
EPS = 1e-3 * np.array([[1.0, 0.4, -0.3], [0.4, -0.6, 0.2], [-0.3, 0.2, 0.8]])   # symmetric


@pytest.mark.parametrize("moved", [False, True], ids=["in place", "rotated 90deg + 10 m"])
def test_patch_uniform_strain(body, perturbed_box, moved):
    X, T, interior = perturbed_box
    x = X + X @ EPS.T                    # F = I + ε symmetric positive: R = I, co-rotated strain = ε
    Q = Q90 if moved else np.eye(3)
    if moved:
        x = x @ Q.T + SHIFT
    out = body.internal_forces(x, None)
    assert isinstance(out, InternalForces)
    f = out.f_elastic.reshape(-1, 3)
    scale = np.abs(f).max()
    assert scale > 0
    assert np.abs(f[interior]).max() < 1e-10 * scale            # interior nodes: zero to roundoff
    assert np.abs(f[~interior]).max() > 0.1 * scale             # boundary carries the traction
    # exact uniform stress in every (irregular) tet, world axes
    sigma = hooke(EPS)
    s = body.stress(x)
    assert s.shape == (body.n_elements, 3, 3)
    np.testing.assert_allclose(s, np.broadcast_to(Q @ sigma @ Q.T, s.shape), rtol=0, atol=1e-10 * np.abs(sigma).max())
    np.testing.assert_allclose(body.von_mises(x), von_mises_of(sigma), rtol=1e-10)
    # strain energy of the uniform state: V (μ ε:ε + ½ λ tr(ε)²)
    W = np.prod(SIZE) * (MU * np.sum(EPS * EPS) + 0.5 * LAM * np.trace(EPS) ** 2)
    np.testing.assert_allclose(body.strain_energy(x), W, rtol=1e-10)
    # and the resultant force and moment of the element forces vanish (equilibrium)
    assert np.abs(f.sum(0)).max() < 1e-11 * scale * len(f)
    assert np.abs(np.cross(x - x.mean(0), f).sum(0)).max() < 1e-11 * scale * len(f)


def test_patch_general_affine_field(body, perturbed_box):
    """Non-symmetric uniform F = Q(I + A): co-rotated strain is the stretch S − I of F = R S."""
    X, T, interior = perturbed_box
    A = 1e-3 * np.array([[0.5, 0.9, 0.0], [-0.2, 0.1, 0.7], [0.3, -0.8, -0.4]])
    F = Q90 @ (np.eye(3) + A)
    x = X @ F.T + SHIFT
    Rp, Sp = polar(F)                                            # scipy: F = Rp Sp
    sigma_world = Rp @ hooke(Sp - np.eye(3)) @ Rp.T
    f = body.internal_forces(x, None).f_elastic.reshape(-1, 3)
    assert np.abs(f[interior]).max() < 1e-10 * np.abs(f).max()
    np.testing.assert_allclose(body.stress(x), np.broadcast_to(sigma_world, (body.n_elements, 3, 3)),
                               rtol=0, atol=1e-10 * np.abs(sigma_world).max())


# ---------------------------------------------------------------------------- rigid motion
def test_rigid_motion_gives_no_elastic_or_damping_force(body):
    X = body.nodes0
    f_scale = strain_force_scale(body)
    x = X @ Q90.T + SHIFT
    omega = np.array([0.3, -1.2, 2.0])                           # [rad/s]
    v_rigid = np.array([1.5, -0.5, 4.0]) + np.cross(omega, x - x.mean(0) + 0.4)
    out = body.internal_forces(x, v_rigid, alpha=5.0, beta=2e-3)
    assert np.abs(out.f_elastic).max() < 1e-10 * f_scale
    # damping scale: same speed, but a deformation-rate (vibration-like) velocity field
    rng = np.random.default_rng(1)
    v_vib = rng.normal(size=X.shape) * np.abs(v_rigid).max()
    fd_scale = np.abs(body.internal_forces(x, v_vib, alpha=5.0, beta=2e-3).f_damping).max()
    assert fd_scale > 0
    assert np.abs(out.f_damping).max() < 1e-10 * fd_scale
    # the tangents agree: C annihilates the rigid velocity, K is the rotated K0
    assert np.abs(out.C @ v_rigid.ravel()).max() < 1e-10 * fd_scale
    K0 = body.stiffness_matrix()
    Qb = np.kron(np.eye(body.n_nodes), Q90)
    np.testing.assert_allclose(out.K.toarray(), Qb @ K0.toarray() @ Qb.T, rtol=0, atol=1e-12 * abs(K0).max())


@pytest.mark.parametrize("prestrained", [False, True], ids=["stress-free", "pre-strained"])
def test_constant_drift_and_spin_have_no_drag(body, prestrained):
    X = body.nodes0
    x = X @ Q90.T + SHIFT
    if prestrained:                      # spinning while carrying a 1e-3 strain: still no drag
        x = (X + X @ EPS.T) @ Q90.T + SHIFT
    rng = np.random.default_rng(2)
    v_vib = rng.normal(size=X.shape)
    fd_scale = np.abs(body.internal_forces(x, v_vib, alpha=5.0, beta=2e-3).f_damping).max()
    drift = np.broadcast_to([2.0, -1.0, 0.5], X.shape)
    spin = np.cross([0.0, 0.0, 3.0], x - np.array([10.0, -2.0, 0.0]))   # about an off-body axis
    for v in (drift, spin, drift + spin):
        fd = body.internal_forces(x, v, alpha=5.0, beta=2e-3).f_damping
        assert np.abs(fd).max() < 1e-11 * fd_scale * np.abs(v).max() / np.abs(v_vib).max() * 10


def test_vibration_is_damped_and_damping_is_consistent(body):
    X = body.nodes0
    x = X @ Q90.T + SHIFT
    rng = np.random.default_rng(3)
    v = rng.normal(size=X.shape)
    for alpha, beta in [(5.0, 0.0), (0.0, 2e-3), (5.0, 2e-3)]:
        out = body.internal_forces(x, v, alpha=alpha, beta=beta)
        fd = out.f_damping
        assert v.ravel() @ fd > 0                                # dissipative
        C = out.C
        np.testing.assert_allclose(C @ v.ravel(), fd, rtol=0, atol=1e-12 * np.abs(fd).max())  # f_d = C v
        assert abs(C - C.T).max() < 1e-12 * abs(C).max()
        # momentum-conserving: no net force or moment from internal damping
        f3 = fd.reshape(-1, 3)
        assert np.abs(f3.sum(0)).max() < 1e-11 * np.abs(f3).sum()
        assert np.abs(np.cross(x - x.mean(0), f3).sum(0)).max() < 1e-11 * np.abs(f3).sum() * np.ptp(x)
    # C is positive semi-definite with exactly 6 zero modes (the rigid velocities)
    ev = np.linalg.eigvalsh(out.C.toarray())
    assert ev[0] > -1e-12 * ev[-1]
    assert np.sum(ev < 1e-10 * ev[-1]) == 6


def test_single_tet_damping_equals_rayleigh_on_deformation_modes():
    """In the reference configuration, for a velocity orthogonal to the element's rigid modes,
    f_damping = (α Mₑ + β Kₑ) v exactly (consistent Mₑ)."""
    X = np.array([[0.0, 0, 0], [0.3, 0.05, 0], [0.1, 0.25, 0.02], [0.05, 0.1, 0.2]])
    g = CorotationalTets(X, np.array([[0, 1, 2, 3]]), E_YOUNG, NU, RHO)
    Ke, Me = g.stiffness_matrix().toarray(), g.mass_matrix().toarray()
    r = X - X.mean(0)
    rigid = [np.tile(e, 4) for e in np.eye(3)] + [np.cross(e, r).ravel() for e in np.eye(3)]
    Tr, _ = np.linalg.qr(np.array(rigid).T)
    v = np.random.default_rng(4).normal(size=12)
    v -= Tr @ (Tr.T @ v)                                          # pure deformation velocity
    alpha, beta = 3.0, 1e-3
    fd = g.internal_forces(X, v.reshape(4, 3), alpha=alpha, beta=beta).f_damping
    np.testing.assert_allclose(fd, (alpha * Me + beta * Ke) @ v, rtol=1e-12, atol=1e-12 * np.abs(fd).max())


def test_objectivity(body):
    X = body.nodes0
    rng = np.random.default_rng(5)
    u = 1e-4 * rng.normal(size=X.shape)
    v = rng.normal(size=X.shape)
    x = X + u
    ref = body.internal_forces(x, v, alpha=5.0, beta=2e-3)
    xr = x @ Q90.T + SHIFT
    vr = v @ Q90.T
    rot = body.internal_forces(xr, vr, alpha=5.0, beta=2e-3)
    scale = np.abs(ref.f_elastic).max()
    np.testing.assert_allclose(rot.f_elastic.reshape(-1, 3), ref.f_elastic.reshape(-1, 3) @ Q90.T,
                               rtol=0, atol=1e-10 * scale)
    dscale = np.abs(ref.f_damping).max()
    np.testing.assert_allclose(rot.f_damping.reshape(-1, 3), ref.f_damping.reshape(-1, 3) @ Q90.T,
                               rtol=0, atol=1e-10 * dscale)
    # a superposed rigid spin of the rotated state changes nothing
    spin = np.cross([0.5, -2.0, 1.0], xr - SHIFT)
    np.testing.assert_allclose(body.internal_forces(xr, vr + spin, alpha=5.0, beta=2e-3).f_damping,
                               rot.f_damping, rtol=0, atol=1e-10 * dscale)
    Qb = np.kron(np.eye(body.n_nodes), Q90)
    for A, B in [(rot.K, ref.K), (rot.C, ref.C)]:
        np.testing.assert_allclose(A.toarray(), Qb @ B.toarray() @ Qb.T, rtol=0, atol=1e-10 * abs(B).max())
    s_ref, s_rot = body.stress(x), body.stress(xr)
    np.testing.assert_allclose(s_rot, Q90 @ s_ref @ Q90.T, rtol=0, atol=1e-10 * np.abs(s_ref).max())
    np.testing.assert_allclose(body.von_mises(xr), body.von_mises(x), rtol=1e-9)


def test_inverted_element_is_pushed_back():
    """A tet whose apex is pushed through its base: R stays a proper rotation (reflection fix)
    and the elastic force drives the apex back up; a flattened tet gives finite forces."""
    X = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 1, 0], [0.0, 0, 1]])
    g = CorotationalTets(X, np.array([[0, 1, 2, 3]]), 1e6, 0.3, 1000.0)
    for z in (-0.5, -1.0, 0.0, 1e-9):
        x = X.copy()
        x[3, 2] = z
        assert g.inverted(x)[0] == (z <= 0)
        f = g.internal_forces(x, np.zeros_like(x), beta=1e-3).f_elastic.reshape(4, 3)
        assert np.all(np.isfinite(f))
        assert -f[3, 2] > 0, z                 # restoring force on the apex points to +z
        s = g.stress(x)
        assert np.all(np.isfinite(s))


def test_forces_are_the_gradient_of_the_strain_energy(body):
    """With the polar R, f_elastic = ∂W/∂x exactly (conservative), at a large-rotation state;
    ``tangent=False`` returns the same forces without K and C."""
    X = body.nodes0
    rng = np.random.default_rng(8)
    x = (X + 1e-3 * rng.normal(size=X.shape)) @ Q90.T + SHIFT
    out = body.internal_forces(x, None, tangent=False)
    assert out.K is None and out.C is None
    full = body.internal_forces(x, None)
    np.testing.assert_array_equal(out.f_elastic, full.f_elastic)
    f = out.f_elastic
    for _ in range(3):
        d = rng.normal(size=X.shape)
        h = 1e-6
        dW = (body.strain_energy(x + h * d) - body.strain_energy(x - h * d)) / (2 * h)
        np.testing.assert_allclose(dW, f @ d.ravel(), rtol=1e-6)
    assert body.strain_energy(X @ Q90.T + SHIFT) < 1e-20 * body.strain_energy(x)
    np.testing.assert_allclose(body.strain_energy(x), body.strain_energy((x - SHIFT) @ Q90 + 7.0), rtol=1e-10)


# ---------------------------------------------------------------------------- mass
def test_mass_totals_invariance_and_rigid_kinetic_energy(body):
    V = np.prod(SIZE)
    np.testing.assert_allclose(body.element_volumes().sum(), V, rtol=1e-13)
    X = body.nodes0
    Mc, Ml = body.mass_matrix(), body.mass_matrix(lumped=True)
    for M in (Mc, Ml):
        for d in range(3):
            e = np.zeros(body.ndof)
            e[d::3] = 1.0
            np.testing.assert_allclose(e @ (M @ e), RHO * V, rtol=1e-12)
        assert abs(M - M.T).max() == 0
    np.testing.assert_allclose(Ml.diagonal(), np.asarray(Mc.sum(axis=1)).ravel(), rtol=1e-13)
    # rigidly moved copy of the reference: the very same mass matrices
    moved = CorotationalTets(X @ Q90.T + SHIFT, body.tets, E_YOUNG, NU, RHO)
    for lumped in (False, True):
        A, B = moved.mass_matrix(lumped), body.mass_matrix(lumped)
        assert abs(A - B).max() < 1e-12 * abs(B).max()
    # the consistent mass integrates ∫ρ|ω × r|² exactly (linear field): ωᵀ I_box ω about the
    # box centre (the origin)
    c = np.zeros(3)
    lx, ly, lz = SIZE
    I_box = RHO * V / 12 * np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])
    for w in (np.array([1.0, 0, 0]), np.array([0.3, -1.1, 0.6])):
        v = np.cross(w, X - c).ravel()
        np.testing.assert_allclose(v @ (Mc @ v), w @ I_box @ w, rtol=1e-12)
        assert abs(v @ (Ml @ v) - w @ I_box @ w) > 1e-3 * (w @ I_box @ w)   # lumping is not exact


# ---------------------------------------------------------------------------- tangent
def _fd_tangent_error(body, x, rng, n_dirs=3, h=1e-7):
    """max over random directions of ‖K d − FD‖ / ‖K d‖ (central differences, step h [m])."""
    K = body.internal_forces(x, None).K
    errs = []
    for _ in range(n_dirs):
        d = rng.normal(size=x.shape)
        fp = body.internal_forces(x + h * d, None).f_elastic
        fm = body.internal_forces(x - h * d, None).f_elastic
        fd = (fp - fm) / (2 * h)
        Kd = K @ d.ravel()
        errs.append(np.linalg.norm(Kd - fd) / np.linalg.norm(Kd))
    return max(errs)


def test_tangent_matches_finite_differences(body):
    """K = R Kₑ Rᵀ omits the geometric term (∂R/∂x)·Kₑ u, which is O(|ε|) relative: exact at
    stress-free states (any rigid motion), O(ε) otherwise.  Tested at ε = 1e-6 (as the
    brief's 1e-5 tolerance requires) and shown to scale with ε."""
    X = body.nodes0
    rng = np.random.default_rng(6)
    smooth = np.column_stack([X[:, 0] * X[:, 1], -0.5 * X[:, 0] ** 2 + X[:, 2], X[:, 2] * X[:, 0]])
    errs = {}
    for eps in (0.0, 1e-6, 1e-4, 1e-2):
        x = (X + eps * smooth) @ Q90.T + SHIFT
        errs[eps] = _fd_tangent_error(body, x, rng)
    assert errs[0.0] < 1e-6
    assert errs[1e-6] < 1e-5
    # the remaining mismatch is the omitted geometric term: grows linearly with the strain
    assert 10 < errs[1e-2] / errs[1e-4] < 1000
    assert errs[1e-2] < 0.1


# ---------------------------------------------------------------------------- beam frequencies
def timoshenko_free_free(E, nu, rho, A, I, L, kappa, n_modes=1):
    """Bending frequencies ω [rad/s] of a free-free Timoshenko beam from its frequency equation.

    w = e^{kx}, ψ = P(k) e^{kx} in  κGA(w'' − ψ') + ρAω² w = 0,  EIψ'' + κGA(w' − ψ) + ρIω² ψ = 0
    gives P = k + a/k (a = ρω²/κG) and EI k⁴ + ρω²(I + EI/κG) k² + ρ²Iω⁴/κG − ρAω² = 0, with
    roots ±α, ±iβ below the cut-off.  In the basis cosh αx, sinh αx, cos βx, sin βx the free
    ends (moment EIψ' = 0, shear κGA(w' − ψ) = 0 at x = 0, L) give a 4×4 system whose
    determinant is the frequency equation; its roots are bracketed and refined by brentq.
    """
    G = E / (2 * (1 + nu))
    kG = kappa * G

    def det(w):
        a = rho * w**2 / kG
        Bq = w**2 * rho * (I + E * I / kG)
        Cq = rho**2 * I * w**4 / kG - rho * A * w**2
        disc = np.sqrt(Bq**2 - 4 * E * I * Cq)
        al = np.sqrt((-Bq + disc) / (2 * E * I))
        be = np.sqrt((Bq + disc) / (2 * E * I))
        Pa, Qb = al + a / al, be - a / be
        ch, sh, c, s = np.cosh(al * L), np.sinh(al * L), np.cos(be * L), np.sin(be * L)
        M = np.array([[Pa * al, 0.0, -Qb * be, 0.0],                       # ψ'(0)
                      [0.0, -a / al, 0.0, a / be],                          # w'(0) − ψ(0)
                      [Pa * al * ch, Pa * al * sh, -Qb * be * c, -Qb * be * s],   # ψ'(L)
                      [-a / al * sh, -a / al * ch, -a / be * s, a / be * c]])     # w'(L) − ψ(L)
        return np.linalg.det(M) / ch

    w_eb = 4.730040745 ** 2 * np.sqrt(E * I / (rho * A * L**4))
    grid = np.linspace(0.05, 8.0, 3000) * w_eb
    vals = np.array([det(w) for w in grid])
    roots = [brentq(det, grid[i], grid[i + 1], xtol=1e-13 * w_eb)
             for i in np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))]
    return np.array(roots[:n_modes])


def test_timoshenko_reference_reduces_to_euler_bernoulli():
    """Sanity of the reference: a very slender beam gives the Euler-Bernoulli free-free roots."""
    E, nu, rho, L, b, h = 70e9, 0.3, 2700.0, 1.0, 1e-4, 1e-4
    A, I = b * h, b * h**3 / 12
    kappa = 10 * (1 + nu) / (12 + 11 * nu)
    w = timoshenko_free_free(E, nu, rho, A, I, L, kappa, n_modes=2)
    scale = np.sqrt(E * I / (rho * A * L**4))
    np.testing.assert_allclose(w / scale, [4.730040745 ** 2, 7.853204624 ** 2], rtol=2e-7)
    # a stockier beam (L/h = 50) sits slightly below Euler-Bernoulli (shear and rotary inertia)
    hs = 0.02
    w50 = timoshenko_free_free(E, nu, rho, b * hs, b * hs**3 / 12, L, kappa)[0]
    w50_eb = 4.730040745 ** 2 * np.sqrt(E * hs**2 / 12 / (rho * L**4))
    assert 0.99 < w50 / w50_eb < 0.999


def first_bending_frequency(nodes, tets, E, nu, rho, sigma):
    """Lowest free-free eigenfrequency [rad/s] whose mode moves mainly along z."""
    g = CorotationalTets(nodes, tets, E, nu, rho)
    K, M = g.stiffness_matrix().tocsc(), g.mass_matrix().tocsc()
    lam, vec = sla.eigsh(K, k=10, M=M, sigma=sigma, which="LM")
    order = np.argsort(lam)
    for lam_i, phi in zip(lam[order], vec[:, order].T):
        if lam_i < 1e-6 * sigma:                                 # the six rigid-body modes
            continue
        u = phi.reshape(-1, 3)
        if (u[:, 2] ** 2).sum() > 0.8 * (u ** 2).sum():
            return np.sqrt(lam_i)
    raise AssertionError("no z-bending mode found")


def test_beam_bending_frequency_converges_to_timoshenko():
    """Free-free prismatic beam L × b × h = 1 × 0.15 × 0.1 m (aluminium), first bending mode
    about the weak axis (deflection along z), Kuhn-split box meshes (20, 1, 2)·m, m = 2..6.

    Measured (2-core VM): ω_h/ω_T − 1 = 12.04%, 6.07%, 3.65%, 2.44%, 1.75% (m = 2..6, up to
    33k DOF); log-log slope of the error vs h 1.76 (pre-asymptotic for linear tets, rising
    toward 2: 1.69 → 1.77 → 1.81 → 1.83 between successive meshes; 1.80 from m = 6 to 7);
    fitting ω_h = ω∞ + C h^p to the three finest meshes (no beam theory involved) gives
    p = 1.77 and ω∞/ω_T − 1 = −0.08%.  Runs in ~5 s.
    """
    E, nu, rho, L, b, h = 70e9, 0.3, 2700.0, 1.0, 0.15, 0.1
    A, I = b * h, b * h**3 / 12
    kappa = 10 * (1 + nu) / (12 + 11 * nu)                       # Cowper, rectangle
    w_t = timoshenko_free_free(E, nu, rho, A, I, L, kappa)[0]
    t0 = time.perf_counter()
    ms = np.array([2, 3, 4, 5, 6])
    w_h = np.array([first_bending_frequency(*box_tets((L, b, h), (20 * m, 1 * m, 2 * m)), E, nu, rho,
                                            sigma=0.8 * w_t**2) for m in ms])
    elapsed = time.perf_counter() - t0
    err = w_h / w_t - 1
    hs = L / (20 * ms)
    slope = np.polyfit(np.log(hs), np.log(err), 1)[0]
    local = np.diff(np.log(err)) / np.diff(np.log(hs))
    # observed order and limit of the 3D results alone (no beam theory): ω_h = ω∞ + C h^p
    # through the three finest meshes
    h3, w3 = hs[-3:], w_h[-3:]
    ratio = (w3[0] - w3[1]) / (w3[1] - w3[2])
    p = brentq(lambda q: (h3[0] ** q - h3[1] ** q) / (h3[1] ** q - h3[2] ** q) - ratio, 0.5, 6.0)
    w_inf = w3[2] - (w3[1] - w3[2]) * h3[2] ** p / (h3[1] ** p - h3[2] ** p)
    print(f"\nTimoshenko ω = {w_t:.2f} rad/s; errors {np.round(100 * err, 3)} %; log-log slope {slope:.3f}; "
          f"local slopes {np.round(local, 3)}; 3-mesh observed order {p:.3f}, "
          f"extrapolated/Timoshenko − 1 = {100 * (w_inf / w_t - 1):.3f} %; {elapsed:.1f} s")
    assert np.all(err > 0) and np.all(np.diff(err) < 0)          # linear tets are too stiff, monotone
    assert 1.6 < slope < 2.3                                     # ≈ 2 for linear elements
    assert np.all(np.diff(local) > -0.05)                        # the local rate approaches 2 from below
    assert err[-1] < 0.03                                        # within 3% at the finest mesh
    assert 1.5 < p < 2.5                                         # order from the 3D results alone
    assert abs(w_inf / w_t - 1) < 0.01                           # the 3D limit is Timoshenko's


# ---------------------------------------------------------------------------- bad input
def test_bad_input_errors():
    X, T = box_tets((1, 1, 1), (2, 1, 1))
    CorotationalTets(X, T, E_YOUNG, NU, RHO)                     # valid
    bad = T.copy()
    bad[3, [2, 3]] = bad[3, [3, 2]]
    with pytest.raises(ValueError, match=r"^tet 3: inverted \(volume -8\.3e-02 m³\)$"):
        CorotationalTets(X, bad, E_YOUNG, NU, RHO)
    flat = X.copy()
    flat[T[5, 3]] = flat[T[5, 0]] + 0.5 * (flat[T[5, 1]] - flat[T[5, 0]]) + 0.5 * (flat[T[5, 2]] - flat[T[5, 0]])
    with pytest.raises(ValueError, match=r"^tet \d+: (degenerate|inverted) \(volume"):
        CorotationalTets(flat, T, E_YOUNG, NU, RHO)
    with pytest.raises(ValueError, match=r"^poisson: .*0\.5"):
        CorotationalTets(X, T, E_YOUNG, 0.5, RHO)
    with pytest.raises(ValueError, match=r"^poisson: "):
        CorotationalTets(X, T, E_YOUNG, -1.0, RHO)
    with pytest.raises(ValueError, match=r"^young: .*got 0"):
        CorotationalTets(X, T, 0.0, NU, RHO)
    with pytest.raises(ValueError, match=r"^density: "):
        CorotationalTets(X, T, E_YOUNG, NU, -1.0)
    oob = T.copy()
    oob[4, 1] = len(X)
    with pytest.raises(ValueError, match=rf"^tet 4: node index {len(X)} out of range \[0, {len(X)}\)$"):
        CorotationalTets(X, oob, E_YOUNG, NU, RHO)
    # two separate boxes in one group
    X2, T2 = box_tets((1, 1, 1), (1, 1, 1), center=(3, 0, 0))
    Xd, Td = np.vstack([X, X2]), np.vstack([T, T2 + len(X)])
    with pytest.raises(ValueError, match=r"^mesh is disconnected: 2 components$"):
        check_connected(len(Xd), Td)
    with pytest.raises(ValueError, match=r"^mesh is disconnected: 2 components$"):
        CorotationalTets(Xd, Td, E_YOUNG, NU, RHO)
    with pytest.raises(ValueError, match=r"^mesh is disconnected: 2 components$"):   # an unused node
        CorotationalTets(np.vstack([X, [[5.0, 5, 5]]]), T, E_YOUNG, NU, RHO)
    g = CorotationalTets(X, T, E_YOUNG, NU, RHO)
    with pytest.raises(ValueError, match=r"^x: must have shape"):
        g.internal_forces(X[:-1], None)
    with pytest.raises(ValueError, match=r"^v: must have shape"):
        g.internal_forces(X, X[:-1], beta=1e-3)


# ---------------------------------------------------------------------------- meshes
@pytest.mark.parametrize("split", [5, 6])
def test_box_mesh_conforming_and_oriented(split):
    div = (4, 3, 2)
    X, T = box_tets((1.0, 0.6, 0.4), div, center=(1.0, -2.0, 0.5), split=split)
    assert T.shape == (split * np.prod(div), 4)
    vol = signed_volumes(X, T)
    assert vol.min() > 0
    np.testing.assert_allclose(vol.sum(), 0.24, rtol=1e-13)
    np.testing.assert_allclose(X.mean(0), [1.0, -2.0, 0.5], atol=1e-14)
    F = boundary_faces(T)
    nx, ny, nz = div
    assert len(F) == 4 * (nx * ny + ny * nz + nx * nz)           # conforming: only the surface is open
    p = X[F]
    area = 0.5 * np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    np.testing.assert_allclose(area.sum(0), 0, atol=1e-14)
    np.testing.assert_allclose((np.einsum("fi,fi->f", p.mean(1), area) / 3).sum(), 0.24, rtol=1e-13)  # outward
    check_connected(len(X), T)


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_cylinder_mesh(axis):
    n_around, R, L = 16, 0.1, 0.8
    X, T = cylinder_tets(R, L, n_radial=3, n_around=n_around, n_length=5, axis=axis)
    vol = signed_volumes(X, T)
    assert vol.min() > 0
    np.testing.assert_allclose(vol.sum(), 0.5 * n_around * R**2 * np.sin(2 * np.pi / n_around) * L, rtol=1e-12)
    a = "xyz".index(axis)
    np.testing.assert_allclose(np.ptp(X[:, a]), L)
    others = [i for i in range(3) if i != a]
    np.testing.assert_allclose(np.hypot(X[:, others[0]], X[:, others[1]]).max(), R)
    assert len(boundary_faces(T)) == 2 * n_around * 5 + 2 * n_around * (2 * 3 - 1)
    g = CorotationalTets(X, T, E_YOUNG, NU, RHO)                 # usable as is
    np.testing.assert_allclose(g.mass_matrix().sum() / 3, RHO * vol.sum(), rtol=1e-12)


def test_beam_line():
    X, S = beam_line(2.0, 4, axis="y", center=(1.0, 0.0, 0.0))
    np.testing.assert_allclose(X[:, 1], [-1, -0.5, 0, 0.5, 1])
    np.testing.assert_allclose(X[:, 0], 1.0)
    np.testing.assert_array_equal(S, [[0, 1], [1, 2], [2, 3], [3, 4]])
    check_connected(len(X), S)
    with pytest.raises(ValueError, match="disconnected: 2 components"):
        check_connected(len(X), S[[0, 2, 3]])
