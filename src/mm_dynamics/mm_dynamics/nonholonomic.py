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
Differentiating G Σ = const gives Σ̇ ξ = −(GᵀG)⁻¹ Gᵀ Ġ t, the platform part of Ṡη.

The compiled ``kernels.constrained_state_kernel`` evaluates S, Ṡη and q̇ from these formulas
(``state.evaluate`` calls it); this module packs the model's constants for it, checks the
mobility and builds A(q) independently from Pinocchio's frame Jacobians (the tests' reference).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from . import kernels
from .errors import ConfigError

if TYPE_CHECKING:   # model.py builds its layout here, and state.py imports model.py
    from .model import MobileManipulator
    from .state import RobotData


@dataclass(frozen=True)
class StateLayout:
    """The model's constants of :func:`mm_dynamics.kernels.constrained_state_kernel`, packed once per model
    (column meanings: the ``WF_*``, ``WI_*`` and dims constants of ``kernels``).

    dims (10,) int; wf (w, 6) / wi (w, 5): fixed and steered wheels (contact position, 1/r, heading, steering
    coupling and Ackermann length; spin, steering and group indices); mob (δm, w) the mobility weights;
    cf (c, 4) / ci (c, 4): castors; qmap (k, 3) int: (kind, seed index, q_pin index) of the continuous and arm
    joints (kind 0: angle, 1: cos/sin pair).
    """

    dims: np.ndarray
    wf: np.ndarray
    wi: np.ndarray
    mob: np.ndarray
    cf: np.ndarray
    ci: np.ndarray
    qmap: np.ndarray


def state_layout(mm: MobileManipulator) -> StateLayout:
    """Pack the constants of ``mm`` (a MobileManipulator being built) for the state kernel."""
    rolling = [(k, wi) for k, wi in enumerate(mm.wheels) if wi.spec.kind != "castor"]
    wf = np.zeros((len(rolling), 6))
    wi_ = np.full((len(rolling), 5), -1, dtype=np.int64)
    for j, (_, wi) in enumerate(rolling):
        w = wi.spec
        coupling = kernels.COUPLING_NONE
        length = 0.0
        if wi.group >= 0:
            coupling = kernels.COUPLING_IDENTITY if w.steering.coupling == "identity" else kernels.COUPLING_ACKERMANN
            length = w.position[0] - w.steering.rear_axle_x
        wf[j] = (w.position[0], w.position[1], 1.0 / w.radius, w.heading, coupling, length)
        wi_[j] = (wi.spin_v, wi.spin_seed, wi.group, wi.steer_v, wi.steer_q)
    names = [wi.spec.name for _, wi in rolling]
    mob = np.zeros((mm.n_mobility, len(rolling)))
    for i, item in enumerate(mm.spec.platform.mobility):
        for name, weight in item.items():
            mob[i, names.index(name)] = weight
    castors = [wi for wi in mm.wheels if wi.spec.kind == "castor"]
    cf = np.array([(wi.spec.position[0], wi.spec.position[1], 1.0 / wi.spec.trail, 1.0 / wi.spec.radius)
                   for wi in castors], float).reshape(-1, 4)
    ci = np.array([(wi.swivel_v, wi.spin_v, wi.swivel_seed, wi.spin_seed) for wi in castors],
                  dtype=np.int64).reshape(-1, 4)
    qmap = [(1, s, q) for s, q in zip(*mm._plat_cs)] + [(1, s, q) for s, q in zip(*mm._arm_cs)]
    qmap += [(0, s, q) for s, q in zip(*mm._arm_direct)]
    dims = np.array([mm.nv, mm.n_eta, mm.n_seed, mm.n_mobility, mm.eta_group0, mm.eta_arm0, mm.seed_arm0,
                     mm.arm_v0, mm.n_arm, mm.n_groups], dtype=np.int64)
    return StateLayout(dims, wf, wi_, mob, cf, ci, np.array(qmap, dtype=np.int64).reshape(-1, 3))


def _rows(beta, lx, ly):
    c, s = np.cos(beta), np.sin(beta)
    X = np.column_stack([c, s, lx * s - ly * c])   # x_wᵀ V_j: longitudinal speed
    Y = np.column_stack([-s, c, lx * c + ly * s])  # y_wᵀ V_j: lateral speed
    return X, Y


def check_mobility(mm: MobileManipulator) -> None:
    """Degree of mobility δm = 3 − rank C₁ must equal the number of mobility speeds."""
    lay = mm.state_layout
    src = mm.spec.source
    if not len(lay.wf):
        raise ConfigError(src, "wheels", "need at least one fixed or steered wheel")
    X, Y = _rows(lay.wf[:, kernels.WF_HEADING], lay.wf[:, kernels.WF_LX], lay.wf[:, kernels.WF_LY])
    dm = 3 - np.linalg.matrix_rank(Y, tol=1e-9)
    if dm != mm.n_mobility:
        raise ConfigError(src, "platform.mobility",
                          f"the wheels give {dm} mobility degree(s) but {mm.n_mobility} speed(s) are listed")
    if dm == 0:
        raise ConfigError(src, "wheels", "the wheel layout admits no motion")
    if np.linalg.matrix_rank(np.vstack([Y, lay.mob @ X]), tol=1e-9) != 3:
        raise ConfigError(src, "platform.mobility", "the mobility speeds do not fix the platform twist")


def wheel_frames(mm: MobileManipulator, data: RobotData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Jw (w, 6, nv), centers (w, 3), axles (w, 3)) of every wheel at ``data``'s configuration (a RobotData):
    Pinocchio's wheel-center Jacobians (world-aligned, at the center), positions [m] and spin axes y_w."""
    model, pd = mm.model, data.pin
    pin.computeJointJacobians(model, pd, data.q_pin)
    nw = len(mm.wheels)
    Jw = np.empty((nw, 6, model.nv))
    centers, axles = np.empty((nw, 3)), np.empty((nw, 3))
    for j, jid in enumerate(mm.wheel_joints):
        Jw[j] = pin.getJointJacobian(model, pd, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        oMi = pd.oMi[jid]
        centers[j] = oMi.translation
        axles[j] = oMi.rotation[:, 1]
    return Jw, centers, axles


def rolling_constraint_matrix(mm: MobileManipulator, data: RobotData) -> np.ndarray:
    """A(q) (2w, nv) at ``data``'s configuration (a RobotData) from Pinocchio's wheel Jacobians, independent of
    the state kernel's S: row pair j is the (longitudinal, lateral) horizontal velocity of wheel j's material
    contact point [m/s per unit v] (``kernels.ground_geometry_kernel``)."""
    Jw, centers, axles = wheel_frames(mm, data)
    nw = len(mm.wheels)
    A = np.empty((2 * nw, mm.nv))
    kernels.ground_geometry_kernel(Jw, centers, axles, mm.wheel_radius, np.zeros(3), A, np.empty((nw, 3)),
                                   np.empty((nw, 3)), np.empty((nw, 3)))
    return A
