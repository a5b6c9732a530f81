"""The one validation of an element group's isotropic linear-elastic material (object files and the element
constructors give the same messages, ``"<key>: <what is wrong> (got <value>)"``)."""

from __future__ import annotations

import math


def check_material(young: float, poisson: float, density: float) -> tuple[float, float, float]:
    """(E [Pa], ν [-], ρ [kg/m³]) as floats, or ValueError naming the first bad key: E > 0, −1 < ν < 0.5 (the
    isotropic range; ν → 0.5 locks volume), ρ > 0, all finite."""
    E, nu, rho = float(young), float(poisson), float(density)
    if not (math.isfinite(E) and E > 0.0):
        raise ValueError(f"young: must be positive and finite, in Pa (got {young!r})")
    if not (math.isfinite(nu) and -1.0 < nu < 0.5):
        raise ValueError(f"poisson: must satisfy -1 < poisson < 0.5 (got {poisson!r})")
    if not (math.isfinite(rho) and rho > 0.0):
        raise ValueError(f"density: must be positive and finite, in kg/m³ (got {density!r})")
    return E, nu, rho
