"""Steering couplings φ^{w_j}(φ) of Tanner 2001 §2.1 and their first two derivatives.

All steering angles of a group are kinematically coupled to one coordinate φ
(Tanner 2001 §2.1: "assume φ^{w_j} = φ^{w_j}(φ)").  Besides the angle we need
dφ^{w_j}/dφ (it enters S, eq. 4's ω₄) and d²φ^{w_j}/dφ² (it enters Ṡη).
"""

from __future__ import annotations

import math

from .config import SteeringSpec


def steering_angle(spec: SteeringSpec, position: tuple[float, float], phi: float) -> tuple[float, float, float]:
    """Wheel steering angle and its derivatives for group angle ``phi``.

    Parameters
    ----------
    spec : SteeringSpec
        ``identity``: φ^w = φ.  ``ackermann``: the wheel's axle passes through the
        instantaneous center of rotation on the rear axle line that a virtual
        center wheel at the same x with angle φ defines:
        cot φ^w = cot φ − y_w / l, l = x_w − x_rear (Moshayedi 2022 eq. 142, where
        cot φ_outer − cot φ_inner = d / l).
    position : (float, float)
        Wheel contact point (x, y) in {v} [m].
    phi : float
        Group steering angle φ [rad].

    Returns
    -------
    (beta, dbeta, ddbeta) : angle [rad], dφ^w/dφ [-], d²φ^w/dφ² [1/rad].
    """
    if spec.coupling == "identity":
        return phi, 1.0, 0.0
    length = position[0] - spec.rear_axle_x
    y = position[1]
    s, c = math.sin(phi), math.cos(phi)
    # beta = atan2(l sin φ, l cos φ − y sin φ): smooth through φ = 0.
    den = length * c - y * s
    beta = math.atan2(length * s, den)
    d = length * length * s * s + den * den
    dbeta = length * length / d
    dd = -2.0 * length * y * math.cos(2.0 * phi) + y * y * math.sin(2.0 * phi)
    ddbeta = -length * length * dd / (d * d)
    return beta, dbeta, ddbeta
