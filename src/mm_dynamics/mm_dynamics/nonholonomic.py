"""Rolling constraints A(q) v = 0 and their null-space basis S(q), Ṡη (Tanner 2001 eqs. 1–4, 20).

Derivation (first principles; seed eq. 1 has a sign erratum, see docs/equations.md).
Let t = (v_x, v_y, ω) be the body twist of {v} in {v} axes (Pinocchio's planar
velocity).  The body point above wheel j's contact ℓ_j moves with V_j t,
V_j = [[1, 0, −ℓ_y], [0, 1, ℓ_x]].  For a wheel with heading x_w = (cos β, sin β),
axle y_w = (−sin β, cos β), radius r and spin rate ṡ about y_w, the velocity of the
wheel's material contact point is V_j t + (steer/swivel term) − r ṡ x_w, so

* no skid (lateral, eqs. 1–2):  y_wᵀ V_j t = 0                   (fixed, steered)
* no slip (longitudinal, eq. 3): ṡ = x_wᵀ V_j t / r                (eq. 4, ω₁..₃)
* castor with trail d behind swivel point s (heading ψ relative to {v}):
  ψ̇ = y_wᵀ V_s t / d − ω  and  ṡ = x_wᵀ V_s t / r.
* steered wheels: β̇_j = (dφ^{w_j}/dφ) φ̇                          (eq. 4, ω₄)

The lateral rows C₁(β) t = 0 leave a δm-dimensional space of admissible twists.
The mobility speeds ξ = W X t (weighted rolling speeds, ``platform.mobility``)
fix coordinates on it: t = Σ ξ with G Σ = [0; I], G = [C₁; W X] of full column rank,
so Σ = (GᵀG)⁻¹ (W X)ᵀ.  Redundant lateral rows (two wheels on one axle) are fine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .errors import ConfigError


@dataclass(frozen=True)
class _Wheel:
    """Constants of one fixed or steered wheel used in the hot loop."""

    k: int            # index in mm.wheels
    lx: float
    ly: float
    inv_r: float
    spin_v: int
    spin_seed: int
    heading: float    # fixed wheels
    group: int        # steered: steering group, else -1
    steer_v: int
    X0: tuple[float, float, float]  # fixed wheels: constant rows x_wᵀ V_j, y_wᵀ V_j
    Y0: tuple[float, float, float]


@dataclass(frozen=True)
class _Castor:
    sx: float
    sy: float
    inv_d: float
    inv_r: float
    swivel_v: int
    spin_v: int
    swivel_seed: int
    spin_seed: int


@dataclass(frozen=True)
class _Layout:
    wheels: tuple[_Wheel, ...]
    castors: tuple[_Castor, ...]
    mobility: tuple[tuple[tuple[int, float], ...], ...]  # per speed: (wheel position in ``wheels``, weight)
    s_template: np.ndarray   # S with the constant arm identity block filled in
    s_flat: np.ndarray       # flat indices of the configuration-dependent entries of S, in fill order
    gtg_const: tuple[float, ...]   # (a00, a01, a02, a11, a12, a22) of GᵀG from rows that never change
    mobility_const: tuple[bool, ...]  # mobility row uses fixed wheels only (constant row)


def _layout(mm) -> _Layout:
    """Per-model constants for :func:`velocity_maps` (built once, cached on the model)."""
    cache = getattr(mm, "_nh_layout", None)
    if cache is not None:
        return cache
    wheels = []
    for k, wi in enumerate(mm.wheels):
        w = wi.spec
        if w.kind == "castor":
            continue
        c, s = math.cos(w.heading), math.sin(w.heading)
        lx, ly = w.position
        wheels.append(_Wheel(k, lx, ly, 1.0 / w.radius, wi.spin_v, wi.spin_seed, w.heading, wi.group, wi.steer_v,
                             (c, s, lx * s - ly * c), (-s, c, lx * c + ly * s)))
    castors = tuple(_Castor(wi.spec.position[0], wi.spec.position[1], 1.0 / wi.spec.trail, 1.0 / wi.spec.radius,
                            wi.swivel_v, wi.spin_v, wi.swivel_seed, wi.spin_seed)
                    for wi in mm.wheels if wi.spec.kind == "castor")
    names = [mm.wheels[w.k].spec.name for w in wheels]
    mobility = tuple(tuple((names.index(n), wgt) for n, wgt in item.items()) for item in mm.spec.platform.mobility)
    dm = mm.n_mobility
    rows, cols = [], []
    for r in range(3):                       # twist = Σ ξ
        for c in range(dm):
            rows.append(r), cols.append(c)
    for w in wheels:                         # spins
        for c in range(dm):
            rows.append(w.spin_v), cols.append(c)
    for w in wheels:                         # steering joints
        if w.group >= 0:
            rows.append(w.steer_v), cols.append(mm.eta_group0 + w.group)
    for c_ in castors:                       # castor swivel and spin
        for c in range(dm):
            rows.append(c_.swivel_v), cols.append(c)
        for c in range(dm):
            rows.append(c_.spin_v), cols.append(c)
    template = np.zeros((mm.nv, mm.n_eta))
    if mm.n_arm:
        template[mm.arm_v0:, mm.eta_arm0:] = np.eye(mm.n_arm)
    rows_a, cols_a = np.array(rows, int), np.array(cols, int)
    const = tuple(all(wheels[j].group < 0 for j, _ in item) for item in mobility)
    const_rows = [np.array(w.Y0) for w in wheels if w.group < 0]
    for item, is_const in zip(mobility, const):
        if is_const:
            const_rows.append(sum(wgt * np.array(wheels[j].X0) for j, wgt in item))
    gtg = sum(np.outer(r, r) for r in const_rows) if const_rows else np.zeros((3, 3))
    cache = _Layout(tuple(wheels), castors, mobility, template,
                    np.ravel_multi_index((rows_a, cols_a), template.shape),
                    tuple(float(gtg[i, j]) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))), const)
    mm._nh_layout = cache
    return cache


def _rows(beta, lx, ly):
    c, s = np.cos(beta), np.sin(beta)
    X = np.column_stack([c, s, lx * s - ly * c])   # x_wᵀ V_j: longitudinal speed
    Y = np.column_stack([-s, c, lx * c + ly * s])  # y_wᵀ V_j: lateral speed
    return X, Y


def check_mobility(mm) -> None:
    """Degree of mobility δm = 3 − rank C₁ must equal the number of mobility speeds."""
    lay = _layout(mm)
    src = mm.spec.source
    if not lay.wheels:
        raise ConfigError(src, "wheels", "need at least one fixed or steered wheel")
    lx = np.array([w.lx for w in lay.wheels])
    ly = np.array([w.ly for w in lay.wheels])
    X, Y = _rows(np.array([w.heading for w in lay.wheels]), lx, ly)
    dm = 3 - np.linalg.matrix_rank(Y, tol=1e-9)
    if dm != mm.n_mobility:
        raise ConfigError(src, "platform.mobility",
                          f"the wheels give {dm} mobility degree(s) but {mm.n_mobility} speed(s) are listed")
    if dm == 0:
        raise ConfigError(src, "wheels", "the wheel layout admits no motion")
    weights = np.zeros((dm, len(lay.wheels)))
    for i, item in enumerate(lay.mobility):
        for j, wgt in item:
            weights[i, j] = wgt
    if np.linalg.matrix_rank(np.vstack([Y, weights @ X]), tol=1e-9) != 3:
        raise ConfigError(src, "platform.mobility", "the mobility speeds do not fix the platform twist")


def _inv3_sym(a00, a01, a02, a11, a12, a22):
    """Inverse of a symmetric positive-definite 3×3 matrix by cofactors (scalars, row-major 9-tuple)."""
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    inv_det = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    return (c00 * inv_det, c01 * inv_det, c02 * inv_det, c11 * inv_det, c12 * inv_det, c22 * inv_det)


def velocity_maps(mm, q_seed: np.ndarray, eta: np.ndarray, steer: list | None = None):
    """Null-space basis and its derivative at one state.

    Parameters
    ----------
    mm : MobileManipulator
    q_seed : (n_seed,) seed coordinates.
    eta : (n_eta,) reduced speeds η.
    steer : optional precomputed ``mm.steering_angles(q_seed)``.

    Returns
    -------
    S : (nv, n_eta) with v = S(q) η (Pinocchio velocity).
    sdot_eta : (nv,) Ṡ(q, q̇) η.
    qdot_seed : (n_seed,) time derivative of q_seed.

    Notes
    -----
    Written with scalar arithmetic on purpose: the platform part is a handful of
    3-vectors, where numpy's per-call overhead would dominate (see bench/).
    """
    lay = mm._nh_layout
    if steer is None:
        steer = mm.steering_angles(q_seed)
    dm, g0 = mm.n_mobility, mm.eta_group0
    eta_l = eta.tolist()
    xi = eta_l[:dm]
    # rows X_j (longitudinal) and Y_j (lateral) of every fixed/steered wheel, and β̇_j
    X, Y, bdot = [], [], []
    cos, sin = math.cos, math.sin
    for w in lay.wheels:
        if w.group >= 0:
            b, db, _ = steer[w.k]
            bdot.append(db * eta_l[g0 + w.group])
            c, s = cos(b), sin(b)
            lx, ly = w.lx, w.ly
            X.append((c, s, lx * s - ly * c))
            Y.append((-s, c, lx * c + ly * s))
        else:
            bdot.append(0.0)
            X.append(w.X0)
            Y.append(w.Y0)
    R = []
    for item in lay.mobility:
        r0 = r1 = r2 = 0.0
        for j, wgt in item:
            x = X[j]
            r0 += wgt * x[0]; r1 += wgt * x[1]; r2 += wgt * x[2]
        R.append((r0, r1, r2))
    # GᵀG over G = [Y; R]: constant rows precomputed, the steering-dependent ones added here
    a00, a01, a02, a11, a12, a22 = lay.gtg_const
    dynamic_rows = [Y[j] for j, w in enumerate(lay.wheels) if w.group >= 0]
    dynamic_rows += [r for r, is_const in zip(R, lay.mobility_const) if not is_const]
    for r0, r1, r2 in dynamic_rows:
        a00 += r0 * r0; a01 += r0 * r1; a02 += r0 * r2
        a11 += r1 * r1; a12 += r1 * r2; a22 += r2 * r2
    i00, i01, i02, i11, i12, i22 = _inv3_sym(a00, a01, a02, a11, a12, a22)
    sigma = []                                        # columns of Σ = (GᵀG)⁻¹ Rᵀ
    t0 = t1 = t2 = 0.0
    for (r0, r1, r2), x in zip(R, xi):
        c0 = i00 * r0 + i01 * r1 + i02 * r2
        c1 = i01 * r0 + i11 * r1 + i12 * r2
        c2 = i02 * r0 + i12 * r1 + i22 * r2
        sigma.append((c0, c1, c2))
        t0 += c0 * x; t1 += c1 * x; t2 += c2 * x
    Xt = [x0 * t0 + x1 * t1 + x2 * t2 for x0, x1, x2 in X]
    Yt = [y0 * t0 + y1 * t1 + y2 * t2 for y0, y1, y2 in Y]
    # Gᵀ (Ġ t): lateral rows give −β̇ X_j·t, mobility rows Σ w β̇_j Y_j·t
    g0_ = g1_ = g2_ = 0.0
    for (y0, y1, y2), bd, xt in zip(Y, bdot, Xt):
        if bd != 0.0:
            e = -bd * xt
            g0_ += y0 * e; g1_ += y1 * e; g2_ += y2 * e
    for (r0, r1, r2), item, is_const in zip(R, lay.mobility, lay.mobility_const):
        if is_const:
            continue  # fixed wheels only: β̇ = 0
        e = 0.0
        for j, wgt in item:
            e += wgt * bdot[j] * Yt[j]
        g0_ += r0 * e; g1_ += r1 * e; g2_ += r2 * e
    td0 = -(i00 * g0_ + i01 * g1_ + i02 * g2_)        # Σ̇ ξ = −(GᵀG)⁻¹ Gᵀ Ġ t
    td1 = -(i01 * g0_ + i11 * g1_ + i12 * g2_)
    td2 = -(i02 * g0_ + i12 * g1_ + i22 * g2_)

    vals = [sig[0] for sig in sigma] + [sig[1] for sig in sigma] + [sig[2] for sig in sigma]
    sd = np.zeros(mm.nv)
    qd = np.zeros(mm.n_seed)
    sd[0], sd[1], sd[2] = td0, td1, td2
    for w, (x0, x1, x2), bd, xt, yt in zip(lay.wheels, X, bdot, Xt, Yt):
        ir = w.inv_r
        for c0, c1, c2 in sigma:
            vals.append((x0 * c0 + x1 * c1 + x2 * c2) * ir)
        sd[w.spin_v] = (bd * yt + x0 * td0 + x1 * td1 + x2 * td2) * ir
        qd[w.spin_seed] = xt * ir
    for w in lay.wheels:
        if w.group >= 0:
            _, db, ddb = steer[w.k]
            vals.append(db)
            pd = eta_l[g0 + w.group]
            sd[w.steer_v] = ddb * pd * pd
    for c_ in lay.castors:
        psi = q_seed[c_.swivel_seed]
        c, s = math.cos(psi), math.sin(psi)
        xc = (c, s, c_.sx * s - c_.sy * c)
        yc = (-s, c, c_.sx * c + c_.sy * s)
        row = (yc[0] * c_.inv_d, yc[1] * c_.inv_d, yc[2] * c_.inv_d - 1.0)   # ψ̇ = row · t
        psidot = row[0] * t0 + row[1] * t1 + row[2] * t2
        xct = xc[0] * t0 + xc[1] * t1 + xc[2] * t2
        yct = yc[0] * t0 + yc[1] * t1 + yc[2] * t2
        vals.extend(row[0] * sig[0] + row[1] * sig[1] + row[2] * sig[2] for sig in sigma)
        vals.extend((xc[0] * sig[0] + xc[1] * sig[1] + xc[2] * sig[2]) * c_.inv_r for sig in sigma)
        sd[c_.swivel_v] = (-psidot * xct + yc[0] * td0 + yc[1] * td1 + yc[2] * td2) * c_.inv_d - td2
        sd[c_.spin_v] = (psidot * yct + xc[0] * td0 + xc[1] * td1 + xc[2] * td2) * c_.inv_r
        qd[c_.swivel_seed] = psidot
        qd[c_.spin_seed] = xct * c_.inv_r
    S = lay.s_template.copy()
    S.flat[lay.s_flat] = vals
    th = q_seed[2]
    ct, st = math.cos(th), math.sin(th)
    qd[0] = ct * t0 - st * t1
    qd[1] = st * t0 + ct * t1
    qd[2] = t2
    if mm.n_groups:
        qd[3:3 + mm.n_groups] = eta[g0:mm.eta_arm0]
    if mm.n_arm:
        qd[mm.seed_arm0:] = eta[mm.eta_arm0:]
    return S, sd, qd


def constrained_state(mm, q_seed: np.ndarray, eta: np.ndarray):
    """Everything a state needs from the seed coordinates, computed once.

    Returns (S, sdot_eta, qdot_seed, q_pin, v) with v = S η the Pinocchio velocity; the
    steering couplings are evaluated once and shared by S and q_pin.
    """
    steer = mm.steering_angles(q_seed)
    S, sd, qd = velocity_maps(mm, q_seed, eta, steer)
    return S, sd, qd, mm.pin_configuration(q_seed, steer), S @ eta


def braked_platform(mm, eta: np.ndarray, free: slice | None) -> bool:
    """True when only the arm moves: ``free`` is the arm's slice of η and every platform speed is zero.

    Then S's arm columns are the identity on the arm joints and Ṡη = 0 (the platform terms of Ṡη are
    products with the zero platform speeds), so the arm-only quantities need no S at all — exact, not
    an approximation (:func:`braked_state`)."""
    return (free is not None and mm.n_arm > 0 and free.start == mm.eta_arm0 and free.stop in (None, mm.n_eta)
            and free.step in (None, 1) and not np.any(eta[:mm.eta_arm0]))


def braked_state(mm, q_seed: np.ndarray, eta: np.ndarray):
    """(q̇_seed, q_pin, v) of a braked platform (see :func:`braked_platform`): v = [0; η_arm], Ṡη = 0."""
    qd = np.zeros(mm.n_seed)
    qd[mm.seed_arm0:] = eta[mm.eta_arm0:]
    v = np.zeros(mm.nv)
    v[mm.arm_v0:] = eta[mm.eta_arm0:]
    return qd, mm.pin_configuration(q_seed), v


def rolling_constraint_matrix(mm, q_pin: np.ndarray) -> np.ndarray:
    """A(q) from Pinocchio frame Jacobians, independent of :func:`velocity_maps`.

    Row pair j is (longitudinal, lateral) horizontal velocity of wheel j's material
    contact point, v_c = v_center + ω × (−r e_z), projected on (x_w, y_w) in world
    axes [m/s per unit v].  Shape (2 w, nv).
    """
    model, data = mm.model, mm.data
    pin.computeJointJacobians(model, data, q_pin)
    pin.updateFramePlacements(model, data)
    rows = []
    for wi in mm.wheels:
        J = pin.getFrameJacobian(model, data, wi.center_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = wi.spec.radius
        Jc = J[:3] + r * np.vstack([-J[4], J[3], np.zeros(model.nv)])  # + r e_z × ω
        axle = data.oMf[wi.center_frame].rotation[:, 1]
        heading = np.array([axle[1], -axle[0], 0.0])  # axle × e_z
        rows.append(heading @ Jc)
        rows.append(axle @ Jc)
    return np.array(rows)
