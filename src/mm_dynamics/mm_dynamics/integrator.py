"""Fixed-step integration of the reduced dynamics that keeps the rolling constraints exactly.

The state is (q_seed, η): the seed's coordinates (plain angles, a vector space) and the
reduced speeds.  The Pinocchio velocity is never integrated; it is reconstructed as
v = S(q) η whenever needed, so A(q) v = 0 holds to round-off at every instant — there
is no constraint drift to stabilize.  The scheme is the classical 4th-order
Runge–Kutta method on ẏ = (K(q) η, η̇(q, η, u)); order 4 is checked by
``tests/test_integrator.py``.  The wheel spin angles and ψ are integrated like any
other coordinate; the holonomic steering coupling φ^{w_j}(φ) is evaluated, not integrated.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .dynamics import actuator_power, forward_dynamics
from .model import MobileManipulator
from .state import RobotData, evaluate

InputFn = Callable[[float, RobotData], np.ndarray]             # (t, state) -> u
LoadFn = Callable[[float, RobotData], "np.ndarray | None"]      # (t, state) -> end-effector load

ORDER = 4


def state_derivative(mm: MobileManipulator, data: RobotData, t: float, inputs: InputFn,
                     load: LoadFn | None = None, free: slice | None = None
                     ) -> tuple[np.ndarray, np.ndarray, float]:
    """(q̇_seed, η̇, actuator power [W]) at data's state (evaluated, any level) and time ``t`` [s] with efforts
    ``inputs(t, data)``; ``free`` locks the other reduced speeds (:func:`mm_dynamics.dynamics.forward_dynamics`)."""
    u = inputs(t, data)
    w = load(t, data) if load is not None else None
    qd, ed = forward_dynamics(mm, data, u, w, free)
    return qd, ed, actuator_power(mm, u, qd)


def rk4_step(mm: MobileManipulator, data: RobotData, t: float, q: np.ndarray, eta: np.ndarray, dt: float,
             inputs: InputFn, load: LoadFn | None = None, free: slice | None = None,
             start: RobotData | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """One classical RK4 step of length ``dt`` [s] from (q, η).

    ``data`` is scratch for the stages (evaluated at ``frames=False``); ``start``, when given, is a data already
    evaluated at (q, η) (the caller's state: it is read, not overwritten) and serves the first stage.
    Returns the new (q_seed, η) and the actuator work done during the step [J],
    integrated with the same RK4 weights (4th order).
    """
    h2 = 0.5 * dt
    first = start if start is not None else evaluate(mm, data, q, eta, frames=False)
    kq1, ke1, p1 = state_derivative(mm, first, t, inputs, load, free)
    kq2, ke2, p2 = state_derivative(mm, evaluate(mm, data, q + h2 * kq1, eta + h2 * ke1, False), t + h2,
                                    inputs, load, free)
    kq3, ke3, p3 = state_derivative(mm, evaluate(mm, data, q + h2 * kq2, eta + h2 * ke2, False), t + h2,
                                    inputs, load, free)
    kq4, ke4, p4 = state_derivative(mm, evaluate(mm, data, q + dt * kq3, eta + dt * ke3, False), t + dt,
                                    inputs, load, free)
    s = dt / 6.0
    return (q + s * (kq1 + 2.0 * kq2 + 2.0 * kq3 + kq4), eta + s * (ke1 + 2.0 * ke2 + 2.0 * ke3 + ke4),
            s * (p1 + 2.0 * p2 + 2.0 * p3 + p4))


def integrate(mm: MobileManipulator, t: float, q: np.ndarray, eta: np.ndarray, duration: float, dt: float,
              inputs: InputFn, load: LoadFn | None = None, substeps: int = 1
              ) -> tuple[np.ndarray, np.ndarray, float]:
    """Advance by ``duration`` [s] in steps of ``dt`` split into ``substeps`` RK4 substeps.

    Returns the final (q_seed, η) and the actuator work [J]."""
    n = int(round(duration / dt))
    if abs(n * dt - duration) > 1e-9 * max(1.0, duration):
        raise ValueError(f"duration {duration} is not a multiple of dt {dt}")
    h = dt / substeps
    work = 0.0
    data = RobotData(mm)
    for k in range(n * substeps):
        q, eta, dw = rk4_step(mm, data, t + k * h, q, eta, h, inputs, load)
        work += dw
    return q, eta, work
