"""Cross sections of the frame elements (``elements.beam``): area, second moments, torsion constant, fiber
distances and the peak-stress parameters of ``kernels.beam_von_mises_kernel`` (SI units).

Local axes: x along the element, y its *width* direction (horizontal for a horizontal beam), z its *height*
direction (vertical).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels import SECTION_RECTANGLE, SECTION_ROUND

__all__ = ["RectangularSection", "CircularSection", "TubeSection"]


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"section {name}: must be a finite number > 0 (got {value!r})")
    return value


@dataclass(frozen=True)
class RectangularSection:
    """Solid rectangle: ``width`` [m] along the element's local y (horizontal for a horizontal beam),
    ``height`` [m] along local z (vertical).

    Properties (SI): ``area`` A [m²], ``Iy`` = ∫z² dA = w h³/12 [m⁴] (bending in the local x-z plane,
    i.e. vertical deflection of a horizontal beam), ``Iz`` = ∫y² dA = h w³/12 [m⁴], ``J`` St Venant
    torsion constant [m⁴], ``c_y`` = w/2, ``c_z`` = h/2 [m] max-stress fiber distances.

    J and the peak torsional shear use the exact St Venant series of Timoshenko & Goodier (1970,
    §109), with long side b and short side t (b ≥ t), summed over odd n until converged (n ≤ 59):

        J      = (b t³/3) [1 − (192/π⁵)(t/b) Σ tanh(nπb/2t)/n⁵]
        τ_max  = (T t/J) [1 − (8/π²) Σ 1/(n² cosh(nπb/2t))]     (mid-point of the long sides)

    (square: J = 0.1406 t⁴, τ_max = T/(0.208 t³); Roark's closed fit
    J ≈ b t³ [1/3 − 0.21 (t/b)(1 − (t/b)⁴/12)] agrees to < 0.5 %).
    """

    width: float
    height: float

    def __post_init__(self):
        object.__setattr__(self, "width", _positive("width", self.width))
        object.__setattr__(self, "height", _positive("height", self.height))

    @property
    def area(self) -> float:
        return self.width * self.height

    @property
    def Iy(self) -> float:
        return self.width * self.height ** 3 / 12.0

    @property
    def Iz(self) -> float:
        return self.height * self.width ** 3 / 12.0

    @property
    def c_y(self) -> float:
        return 0.5 * self.width

    @property
    def c_z(self) -> float:
        return 0.5 * self.height

    def _series(self):
        b, t = max(self.width, self.height), min(self.width, self.height)
        n = np.arange(1, 60, 2, dtype=float)
        arg = n * np.pi * b / (2.0 * t)
        s_j = np.sum(np.tanh(arg) / n ** 5)
        # 1/cosh underflows harmlessly to 0 for large arguments
        with np.errstate(over="ignore"):
            s_t = np.sum(1.0 / (n ** 2 * np.cosh(arg)))
        J = b * t ** 3 / 3.0 * (1.0 - 192.0 / np.pi ** 5 * (t / b) * s_j)
        tau_per_T = t / J * (1.0 - 8.0 / np.pi ** 2 * s_t)
        return J, tau_per_T

    @property
    def J(self) -> float:
        return float(self._series()[0])

    @property
    def torsion_stress_per_torque(self) -> float:
        """τ_max / T [1/m³]: peak St Venant shear stress per unit torque."""
        return float(self._series()[1])

    def shear_coefficient(self, poisson: float) -> float:
        """Cowper (1966) shear coefficient κ = 10(1+ν)/(12+11ν) (same for both planes)."""
        return 10.0 * (1.0 + poisson) / (12.0 + 11.0 * poisson)

    def stress_kernel_params(self) -> tuple[int, float, float, float]:
        """(kind, 1/A, c_y/I_z, c_z/I_y) for ``kernels.beam_von_mises_kernel``: the peak |σ| over the four
        corners (±c_y, ±c_z) is |N|/A + |M_y| c_z/I_y + |M_z| c_y/I_z (exact for linear beam theory: one corner
        always has all three terms of the same sign)."""
        return SECTION_RECTANGLE, 1.0 / self.area, self.c_y / self.Iz, self.c_z / self.Iy


@dataclass(frozen=True)
class TubeSection:
    """Circular tube, ``outer`` and ``inner`` radii [m] (0 ≤ inner < outer; inner = 0 is a solid bar).

    A = π(r_o² − r_i²), I_y = I_z = π(r_o⁴ − r_i⁴)/4, J = π(r_o⁴ − r_i⁴)/2 (exact for circular
    sections), c_y = c_z = r_o, τ_max = T r_o / J.
    """

    outer: float
    inner: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "outer", _positive("outer radius", self.outer))
        inner = float(self.inner)
        if not np.isfinite(inner) or inner < 0.0 or inner >= self.outer:
            raise ValueError(f"section inner radius: must satisfy 0 <= inner < outer "
                             f"(got inner={inner!r}, outer={self.outer!r})")
        object.__setattr__(self, "inner", inner)

    @property
    def area(self) -> float:
        return np.pi * (self.outer ** 2 - self.inner ** 2)

    @property
    def Iy(self) -> float:
        return np.pi * (self.outer ** 4 - self.inner ** 4) / 4.0

    @property
    def Iz(self) -> float:
        return self.Iy

    @property
    def J(self) -> float:
        return 2.0 * self.Iy

    @property
    def c_y(self) -> float:
        return self.outer

    @property
    def c_z(self) -> float:
        return self.outer

    @property
    def torsion_stress_per_torque(self) -> float:
        return self.outer / self.J

    def shear_coefficient(self, poisson: float) -> float:
        """Cowper (1966): κ = 6(1+ν)(1+m²)² / ((7+6ν)(1+m²)² + (20+12ν)m²), m = r_i/r_o."""
        m2 = (self.inner / self.outer) ** 2
        return (6.0 * (1.0 + poisson) * (1.0 + m2) ** 2
                / ((7.0 + 6.0 * poisson) * (1.0 + m2) ** 2 + (20.0 + 12.0 * poisson) * m2))

    def stress_kernel_params(self) -> tuple[int, float, float, float]:
        """(kind, 1/A, r_o/I, r_o/I) for ``kernels.beam_von_mises_kernel``: the peak |σ| on the outer perimeter
        is |N|/A + r_o sqrt(M_y² + M_z²)/I (exact)."""
        return SECTION_ROUND, 1.0 / self.area, self.outer / self.Iy, self.outer / self.Iy


class CircularSection(TubeSection):
    """Solid circular bar of ``radius`` [m]: a :class:`TubeSection` with inner = 0."""

    def __init__(self, radius: float):
        super().__init__(outer=radius, inner=0.0)

    def __repr__(self) -> str:
        return f"CircularSection(radius={self.outer!r})"

    @property
    def radius(self) -> float:
        return self.outer
