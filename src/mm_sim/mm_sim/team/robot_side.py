"""One mobile manipulator of the team: its reduced dynamics (eq. 20) under the grasp load (eq. 17).

Per macro step n: :meth:`RobotSide.exchange` samples the controller (zero-order hold at the control
rate) and reports the operational-space model at the grasp (eq. 21); :meth:`RobotSide.advance` integrates
the reduced dynamics over the macro step (RK4 substeps) with the object's wrench held constant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mm_dynamics.dynamics import (FrameMotion, actuator_names, ee_motion, forward_dynamics, kinetic_energy,
                                  operational_space, potential_energy)
from mm_dynamics.integrator import rk4_step
from mm_dynamics.model import MobileManipulator
from mm_dynamics.state import RobotData, evaluate

from .exchange import RobotExchange


@dataclass
class RobotStep:
    """Result of integrating one macro step (not yet committed); ``data`` is evaluated at (q, η) and stays valid
    until the robot's next ``integrate``."""

    q: np.ndarray
    eta: np.ndarray
    eta_dot: np.ndarray
    work: float
    ee: FrameMotion
    data: RobotData


class RobotSide:
    """State and stepping of one robot.

    Parameters
    ----------
    name : ROS namespace (``mm1``); grasp : object region held.
    mm : MobileManipulator; q, eta : initial state (seed coordinates, reduced speeds).
    controller : callable (t, data) -> u, sampled every ``control_every`` macro steps and held; None when a
        team controller sets ``u`` (TeamSimulation).
    free : slice of η that moves (braked platform: the arm speeds).
    macro_step [s], substeps : RK4 steps per macro step.

    ``data`` is the robot's state evaluated once (full level): the exchange, the team controller and the
    stability margins of this step all read it, and the step's first RK4 stage starts from it.
    """

    def __init__(self, name: str, grasp: str, mm: MobileManipulator, q: np.ndarray, eta: np.ndarray, controller,
                 free: slice | None, macro_step: float, substeps: int, control_every: int = 1) -> None:
        self.name, self.grasp, self.mm = name, grasp, mm
        self.data, self._stage, self._next = RobotData(mm), RobotData(mm), RobotData(mm)
        self.eta_dot = np.zeros(mm.n_eta)
        self.controller, self.free = controller, free
        self.h, self.substeps, self.control_every = macro_step, substeps, control_every
        self.n = 0
        self.work = 0.0            # actuator work since the start [J]
        self.load = np.zeros(6)    # wrench of the object on the end effector over the last step
        self.set_state(q, eta)
        self.u = controller(0.0, self.data) if controller is not None else np.zeros(len(actuator_names(mm)))

    @property
    def t(self) -> float:
        return self.n * self.h

    @property
    def q(self) -> np.ndarray:
        return self.data.q

    @property
    def eta(self) -> np.ndarray:
        return self.data.eta

    def set_state(self, q: np.ndarray, eta: np.ndarray, eta_dot: np.ndarray | None = None,
                  u: np.ndarray | None = None, load: np.ndarray | None = None, n: int | None = None) -> None:
        """Place the robot at (q, η) (evaluated once) and optionally set η̇, u, the load and the step number."""
        evaluate(self.mm, self.data, q, eta)
        for name, value in (("eta_dot", eta_dot), ("u", u), ("load", load)):
            if value is not None:
                setattr(self, name, np.array(value, float))
        if n is not None:
            self.n = n

    def exchange(self) -> RobotExchange:
        """Sample the controller if due and report the operational-space model at t_n."""
        mm = self.mm
        if self.controller is not None and self.n % self.control_every == 0:
            self.u = self.controller(self.t, self.data)
        osp = operational_space(mm, self.data, self.free)
        force = osp.actuator_force(mm, self.u) - osp.mu - osp.nu
        ee = ee_motion(mm, self.data, self.eta_dot)
        return RobotExchange(self.n, ee.p, ee.R, ee.v, ee.w, ee.a, ee.al, osp.Lambda, force)

    def integrate(self, wrench: np.ndarray) -> RobotStep:
        """Integrate the macro step with the end-effector load ``wrench`` held (does not change the state)."""
        mm, u = self.mm, self.u
        h = self.h / self.substeps
        q, eta, work = self.q, self.eta, 0.0
        inputs = lambda t, d: u  # noqa: E731 — zero-order hold of the control
        load = lambda t, d: wrench  # noqa: E731
        for i in range(self.substeps):
            q, eta, dw = rk4_step(mm, self._stage, self.t + i * h, q, eta, h, inputs, load, self.free,
                                  start=self.data if i == 0 else None)
            work += dw
        end = evaluate(mm, self._next, q, eta)
        _, ed = forward_dynamics(mm, end, u, wrench, self.free)
        return RobotStep(end.q, end.eta, ed, work, ee_motion(mm, end, ed), end)

    def commit(self, step: RobotStep, wrench: np.ndarray) -> None:
        if step.data is not self._next:
            raise ValueError("commit: the step is not this robot's last integration")
        self.data, self._next = self._next, self.data
        self.eta_dot = step.eta_dot
        self.work += step.work
        self.load = np.array(wrench, float)
        self.n += 1

    def advance(self, wrench: np.ndarray) -> RobotStep:
        step = self.integrate(wrench)
        self.commit(step, wrench)
        return step

    def energy(self) -> float:
        """Kinetic + gravitational potential energy [J]."""
        return kinetic_energy(self.mm, self.data) + potential_energy(self.mm, self.data)


class RobotView:
    """A robot known only from the states it reports (the graph's controller and stability monitor): its model
    and the latest state, evaluated once (``data``, full level) for everything that reads it."""

    def __init__(self, name: str, mm: MobileManipulator) -> None:
        self.name, self.mm, self.data = name, mm, RobotData(mm)
        self.eta_dot = np.zeros(mm.n_eta)
        self.u = np.zeros(len(actuator_names(mm)))
        self.load = np.zeros(6)

    def set(self, s) -> None:
        """Take a reported ``exchange.RobotState``."""
        evaluate(self.mm, self.data, s.q, s.eta)
        self.eta_dot, self.u, self.load = s.eta_dot, s.u, s.load
