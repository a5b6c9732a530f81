"""Rolling constraints A(q) v = 0 and their null-space basis S(q), Ṡη (seed 001 eqs. 1–4, 20).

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

import numpy as np
import pinocchio as pin

from .errors import ConfigError


def _oriented(mm):
    """Per-model constant arrays for fixed and steered wheels (cached on the model)."""
    cache = getattr(mm, "_oriented_cache", None)
    if cache is not None:
        return cache
    ids = [k for k, wi in enumerate(mm.wheels) if wi.spec.kind != "castor"]
    lx = np.array([mm.wheels[k].spec.position[0] for k in ids])
    ly = np.array([mm.wheels[k].spec.position[1] for k in ids])
    radius = np.array([mm.wheels[k].spec.radius for k in ids])
    names = [mm.wheels[k].spec.name for k in ids]
    weights = np.zeros((mm.n_mobility, len(ids)))
    for i, item in enumerate(mm.spec.platform.mobility):
        for wname, wgt in item.items():
            weights[i, names.index(wname)] = wgt
    spin_v = np.array([mm.wheels[k].spin_v for k in ids], int)
    steered = [(j, mm.wheels[k]) for j, k in enumerate(ids) if mm.wheels[k].group >= 0]
    castors = [wi for wi in mm.wheels if wi.spec.kind == "castor"]
    cache = (ids, lx, ly, radius, weights, spin_v, steered, castors)
    mm._oriented_cache = cache
    return cache


def _rows(beta, lx, ly):
    c, s = np.cos(beta), np.sin(beta)
    X = np.column_stack([c, s, lx * s - ly * c])   # x_wᵀ V_j: longitudinal speed
    Y = np.column_stack([-s, c, lx * c + ly * s])  # y_wᵀ V_j: lateral speed
    return X, Y


def check_mobility(mm) -> None:
    """Degree of mobility δm = 3 − rank C₁ must equal the number of mobility speeds."""
    ids, lx, ly, _, weights, *_ = _oriented(mm)
    src = mm.spec.source
    if not ids:
        raise ConfigError(src, "wheels", "need at least one fixed or steered wheel")
    beta = np.array([mm.wheels[k].spec.heading for k in ids])
    X, Y = _rows(beta, lx, ly)
    rank = np.linalg.matrix_rank(Y, tol=1e-9)
    dm = 3 - rank
    if dm != mm.n_mobility:
        raise ConfigError(src, "platform.mobility",
                          f"the wheels give {dm} mobility degree(s) but {mm.n_mobility} speed(s) are listed")
    if dm == 0:
        raise ConfigError(src, "wheels", "the wheel layout admits no motion")
    G = np.vstack([Y, weights @ X])
    if np.linalg.matrix_rank(G, tol=1e-9) != 3:
        raise ConfigError(src, "platform.mobility", "the mobility speeds do not fix the platform twist")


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
    """
    ids, lx, ly, radius, weights, spin_v, steered, castors = _oriented(mm)
    if steer is None:
        steer = mm.steering_angles(q_seed)
    dm, g0, a0 = mm.n_mobility, mm.eta_group0, mm.eta_arm0
    beta = np.array([mm.wheels[k].spec.heading if mm.wheels[k].group < 0 else steer[k][0] for k in ids])
    X, Y = _rows(beta, lx, ly)
    WX = weights @ X
    G = np.vstack([Y, WX])
    GtG = G.T @ G
    sigma = np.linalg.solve(GtG, WX.T)                       # (3, δm)
    xi = eta[:dm]
    twist = sigma @ xi
    phidot = eta[g0:a0]
    betadot = np.zeros(len(ids))
    for j, wi in steered:
        k = ids[j]
        betadot[j] = steer[k][1] * phidot[wi.group]
    Xt, Yt = X @ twist, Y @ twist
    gdot_t = np.concatenate([-betadot * Xt, weights @ (betadot * Yt)])
    twist_dot = -np.linalg.solve(GtG, G.T @ gdot_t)          # Σ̇ ξ

    nv = mm.nv
    S = np.zeros((nv, mm.n_eta))
    sd = np.zeros(nv)
    qd = np.zeros(mm.n_seed)
    S[0:3, :dm] = sigma
    sd[0:3] = twist_dot
    S[spin_v, :dm] = (X @ sigma) / radius[:, None]
    sd[spin_v] = (betadot * Yt + X @ twist_dot) / radius
    qd[[mm.wheels[k].spin_seed for k in ids]] = Xt / radius
    for j, wi in steered:
        b, db, ddb = steer[ids[j]]
        S[wi.steer_v, g0 + wi.group] = db
        sd[wi.steer_v] = ddb * phidot[wi.group] ** 2
    for wi in castors:
        w = wi.spec
        psi = q_seed[wi.swivel_seed]
        c, s = np.cos(psi), np.sin(psi)
        sx, sy = w.position
        xc = np.array([c, s, sx * s - sy * c])
        yc = np.array([-s, c, sx * c + sy * s])
        row_psi = yc / w.trail - np.array([0.0, 0.0, 1.0])
        psidot = row_psi @ twist
        xct = xc @ twist
        S[wi.swivel_v, :dm] = row_psi @ sigma
        S[wi.spin_v, :dm] = (xc @ sigma) / w.radius
        sd[wi.swivel_v] = (-psidot * xct + yc @ twist_dot) / w.trail - twist_dot[2]
        sd[wi.spin_v] = (psidot * (yc @ twist) + xc @ twist_dot) / w.radius
        qd[wi.swivel_seed] = psidot
        qd[wi.spin_seed] = xct / w.radius
    if mm.n_arm:
        S[mm.arm_v0:, a0:] = np.eye(mm.n_arm)
        qd[mm.seed_arm0:] = eta[a0:]
    th = q_seed[2]
    ct, st = np.cos(th), np.sin(th)
    qd[0] = ct * twist[0] - st * twist[1]
    qd[1] = st * twist[0] + ct * twist[1]
    qd[2] = twist[2]
    qd[3:3 + mm.n_groups] = phidot
    return S, sd, qd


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
        heading = np.cross(axle, np.array([0.0, 0.0, 1.0]))
        rows.append(heading @ Jc)
        rows.append(axle @ Jc)
    return np.array(rows)
