"""The team simulation: m robots + the FE object, stepped by one of three coupling schemes.

- ``cosim``: the co-simulation of :mod:`.object_side` — one exchange per macro step, robots and object
  advance separately (what the node graph runs).
- ``monolithic``: the reference.  The coupled step's equations — every robot's reduced dynamics (RK4
  substeps) under a load W_k held over the step, the object's generalized-α step with its grasp frames
  moving exactly with the end effectors at t_{n+1} (pose, twist, acceleration), and the tie
  W_k + G_k = 0 — are solved together: Newton on the 6m interface wrenches (Broyden updates from the
  Jacobian I + S_obj Λ⁻¹, S_obj the object's dynamic stiffness at the grasps) to ``tol``.  The grasp tie
  then holds to round-off at every macro step; no exchange approximation is left.
- ``bare``: naive motion/force exchange (explicit), kept to show why the exchange matters.
"""

from __future__ import annotations

import numpy as np

from mm_object_fem.dynamics import GraspImpedance, GraspMotion

from .object_side import ObjectSide
from .robot_side import RobotSide

SCHEMES = ("cosim", "monolithic", "bare")


class CouplingDiverged(FloatingPointError):
    """The monolithic interface iteration did not converge."""


class TeamSimulation:
    """Parameters: robots (RobotSide, in grasp order), object side, scheme; tol [N, N m] and max_iter of
    the monolithic interface Newton; an optional team controller (it then sets every robot's efforts)."""

    def __init__(self, robots: list[RobotSide], obj: ObjectSide, scheme: str = "cosim",
                 tol: float = 1e-4, max_iter: int = 40, controller=None) -> None:
        if scheme not in SCHEMES:
            raise ValueError(f"coupling scheme must be one of {SCHEMES}, got {scheme!r}")
        self.robots, self.object, self.scheme = robots, obj, scheme
        self.tol, self.max_iter = tol, max_iter
        self.controller = controller  # team controller: (t, [(data, η̇, W)]) -> [u], at the robots' control rate
        self.task = None              # the controller's task (desired object motion), when there is one
        self.n = 0
        self.interface_iterations = 0

    @property
    def t(self) -> float:
        return self.robots[0].t

    def step(self) -> None:
        if self.controller is not None and self.n % self.robots[0].control_every == 0:
            states = [(r.data, r.eta_dot, r.load) for r in self.robots]   # each state evaluated once
            for r, u in zip(self.robots, self.controller(self.t, states)):
                r.u = u
        records = [r.exchange() for r in self.robots]
        if self.scheme == "monolithic":
            self._monolithic(records)
        else:
            for r, load in zip(self.robots, self.object.advance(records)):
                r.advance(load.wrench)
        self.n += 1

    def _monolithic(self, records) -> None:
        side = self.object
        ga, s = side.integrator, side.state
        if side.R_ref is None:
            side.frames(records)
        m = len(self.robots)
        # predictor: the co-simulation's attached solve from the same state
        attached = {g: GraspImpedance(r.Lambda, r.force) for g, r in zip(side.grasps, records)}
        pred, info = ga.step(s, attached=attached)
        W = -np.concatenate([info.grasp_wrenches[g] for g in side.grasps])
        S_obj, _ = ga.grasp_schur(pred)
        Linv = np.zeros((6 * m, 6 * m))
        for k, r in enumerate(records):
            Linv[6 * k:6 * k + 6, 6 * k:6 * k + 6] = np.linalg.inv(r.Lambda)
        J = np.eye(6 * m) + S_obj @ Linv
        res_prev = W_prev = None
        for it in range(1, self.max_iter + 1):
            steps = [r.integrate(W[6 * k:6 * k + 6]) for k, r in enumerate(self.robots)]
            motions = {g: GraspMotion(st.ee.p, st.ee.R @ R0.T, st.ee.v, st.ee.w, st.ee.a, st.ee.al)
                       for g, st, R0 in zip(side.grasps, steps, side.R_ref)}
            new, info = ga.step(s, grasps=lambda t: motions)
            G = np.concatenate([info.grasp_wrenches[g] for g in side.grasps])
            res = W + G
            if np.abs(res).max() <= self.tol:
                break
            if res_prev is not None:  # Broyden's (good) update of the interface Jacobian
                dW, dr = W - W_prev, res - res_prev
                J += np.outer(dr - J @ dW, dW) / (dW @ dW)
            res_prev, W_prev = res, W.copy()
            W = W - np.linalg.solve(J, res)
        else:
            raise CouplingDiverged(f"monolithic coupling did not converge in {self.max_iter} iterations at "
                                   f"t={self.t:.4f} s (interface residual {np.abs(res).max():.3e} N)")
        self.interface_iterations = it
        for k, (r, st) in enumerate(zip(self.robots, steps)):
            r.commit(st, W[6 * k:6 * k + 6])
        side.state = new
        side.wrenches = G.reshape(m, 6)

    def energy(self) -> float:
        """Total mechanical energy [J]: robots' kinetic + potential, object kinetic + potential + strain."""
        ga, s = self.object.integrator, self.object.state
        obj = ga.obj
        pe = -float(ga.f_gravity[obj.translation_dofs().ravel()] @ s.x.ravel())
        strain = obj.group.strain_energy(s.x, s.R) if obj.dofs_per_node == 6 else obj.group.strain_energy(s.x)
        return sum(r.energy() for r in self.robots) + ga.kinetic_energy(s) + pe + float(strain)

    def actuator_work(self) -> float:
        return sum(r.work for r in self.robots)
