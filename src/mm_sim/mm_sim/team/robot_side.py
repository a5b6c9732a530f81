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

from .exchange import RobotExchange


@dataclass
class RobotStep:
    """Result of integrating one macro step (not yet committed)."""

    q: np.ndarray
    eta: np.ndarray
    eta_dot: np.ndarray
    work: float
    ee: FrameMotion


class RobotSide:
    """State and stepping of one robot.

    Parameters
    ----------
    name : ROS namespace (``mm1``); grasp : object region held.
    mm : MobileManipulator; q, eta : initial state (seed coordinates, reduced speeds).
    controller : callable (t, q, η) -> u, sampled every ``control_every`` macro steps and held; None when a
        team controller sets ``u`` (TeamSimulation).
    free : slice of η that moves (braked platform: the arm speeds).
    macro_step [s], substeps : RK4 steps per macro step.
    """

    def __init__(self, name: str, grasp: str, mm, q: np.ndarray, eta: np.ndarray, controller, free: slice | None,
                 macro_step: float, substeps: int, control_every: int = 1) -> None:
        self.name, self.grasp, self.mm = name, grasp, mm
        self.q, self.eta = np.array(q, float), np.array(eta, float)
        self.eta_dot = np.zeros(mm.n_eta)
        self.controller, self.free = controller, free
        self.h, self.substeps, self.control_every = macro_step, substeps, control_every
        self.n = 0
        self.work = 0.0            # actuator work since the start [J]
        self.u = controller(0.0, self.q, self.eta) if controller is not None else np.zeros(len(actuator_names(mm)))
        self.load = np.zeros(6)    # wrench of the object on the end effector over the last step

    @property
    def t(self) -> float:
        return self.n * self.h

    def exchange(self) -> RobotExchange:
        """Sample the controller if due and report the operational-space model at t_n."""
        mm = self.mm
        if self.controller is not None and self.n % self.control_every == 0:
            self.u = self.controller(self.t, self.q, self.eta)
        osp = operational_space(mm, self.q, self.eta, self.free)
        force = osp.actuator_force(mm, self.u) - osp.mu - osp.nu
        ee = ee_motion(mm, self.q, self.eta, self.eta_dot)
        return RobotExchange(self.n, ee.p, ee.R, ee.v, ee.w, ee.a, ee.al, osp.Lambda, force)

    def integrate(self, wrench: np.ndarray) -> RobotStep:
        """Integrate the macro step with the end-effector load ``wrench`` held (does not change the state)."""
        mm, u = self.mm, self.u
        h = self.h / self.substeps
        q, eta, work = self.q, self.eta, 0.0
        inputs = lambda t, q_, e_: u  # noqa: E731 — zero-order hold of the control
        load = lambda t, q_, e_: wrench  # noqa: E731
        for i in range(self.substeps):
            q, eta, dw = rk4_step(mm, self.t + i * h, q, eta, h, inputs, load, self.free)
            work += dw
        _, ed = forward_dynamics(mm, q, eta, u, wrench, self.free)
        return RobotStep(q, eta, ed, work, ee_motion(mm, q, eta, ed))

    def commit(self, step: RobotStep, wrench: np.ndarray) -> None:
        self.q, self.eta, self.eta_dot = step.q, step.eta, step.eta_dot
        self.work += step.work
        self.load = np.array(wrench, float)
        self.n += 1

    def advance(self, wrench: np.ndarray) -> RobotStep:
        step = self.integrate(wrench)
        self.commit(step, wrench)
        return step

    def energy(self) -> float:
        """Kinetic + gravitational potential energy [J]."""
        return kinetic_energy(self.mm, self.q, self.eta) + potential_energy(self.mm, self.q)
