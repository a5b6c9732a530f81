"""The object side of the co-simulation: the FE object and the grasp wrenches it returns.

Exchange (why impedances and not bare forces: README "Coupling robots and object", and the module docstring of
``mm_object_fem.dynamics``): each robot k sends its operational-space model at the grasp (Λ_k and
F_k − μ_k − ν_k, eq. 21).  The object side attaches those as bodies at the grasp frames and takes one
implicit generalized-α step of the full FE object — the augmented object of eq. (23) with the FE object
in place of M0, C0, K0 — which gives the grasp wrenches G_k; robot k applies W_k = −G_k as its
end-effector load over the step (eq. 17).  Because the stiff tie is solved implicitly with the robots'
impedance inside, the exchange stays stable at the macro step.  At the start of every step the grasp
frames are re-aligned with the poses and twists the robots report, so robot and object never drift apart.

``scheme="bare"`` is the naive exchange kept for comparison: motion out (the grasp frames extrapolated
with the reported acceleration), reaction wrench back — an explicit coupling of a stiff tie.
"""

from __future__ import annotations

import numpy as np

from mm_object_fem.dynamics import GeneralizedAlpha, GraspImpedance, GraspMotion, ObjectState
from mm_object_fem.so3 import rotation_exp

from .exchange import GraspLoad, RobotExchange

SCHEMES = ("cosim", "bare")


class ObjectSide:
    """Parameters: integrator (GeneralizedAlpha with ``grasped`` = the held regions, in robot order),
    state (initial ObjectState with ``frames``), scheme (``cosim`` | ``bare``)."""

    def __init__(self, integrator: GeneralizedAlpha, state: ObjectState, scheme: str = "cosim") -> None:
        if scheme not in SCHEMES:
            raise ValueError(f"object side scheme must be one of {SCHEMES}, got {scheme!r}")
        self.integrator, self.state, self.scheme = integrator, state, scheme
        self.grasps = integrator.grasped
        self.R_ref: list[np.ndarray] | None = None  # end-effector orientations when the grasps closed
        self.wrenches = np.zeros((len(self.grasps), 6))  # G_k of the last step (on the object)
        self.iterations = 0

    def frames(self, records: list[RobotExchange]) -> dict[str, GraspMotion]:
        """Grasp-frame motions from the robots' reports (rotation relative to the grasp-closing pose)."""
        if self.R_ref is None:
            self.R_ref = [r.R.copy() for r in records]
        return {g: GraspMotion(r.p, r.R @ R0.T, r.v, r.w, r.a, r.al)
                for g, r, R0 in zip(self.grasps, records, self.R_ref)}

    def advance(self, records: list[RobotExchange]) -> list[GraspLoad]:
        """One macro step: re-align, step the object, return each robot's load for the step."""
        ga = self.integrator
        if len(records) != len(self.grasps):
            raise ValueError(f"expected {len(self.grasps)} exchange records, got {len(records)}")
        step = records[0].step
        s = ga.resync_grasps(self.state, self.frames(records))
        if self.scheme == "cosim":
            attached = {g: GraspImpedance(r.Lambda, r.force) for g, r in zip(self.grasps, records)}
            new, info = ga.step(s, attached=attached)
        else:
            h = ga.dt
            motions = {g: GraspMotion(f.p + h * f.v + 0.5 * h * h * f.a,
                                      rotation_exp(h * f.w + 0.5 * h * h * f.al) @ f.Rg,
                                      f.v + h * f.a, f.w + h * f.al, f.a, f.al) for g, f in s.frames.items()}
            new, info = ga.step(s, grasps=lambda t: motions)
        self.state = new
        self.iterations = info.iterations
        self.wrenches = np.array([info.grasp_wrenches[g] for g in self.grasps])
        return [GraspLoad(step, -w) for w in self.wrenches]
