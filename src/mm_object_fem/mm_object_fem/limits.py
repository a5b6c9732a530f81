"""Handling limits (seed 001 §1: "handling limitations in order for the objects not to be damaged").

Utilization = value / limit per element (von Mises stress) and per grasp (grasp force
magnitude); the maximum and where it occurs; every value above 1 is an exceedance event.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model import FEObject


@dataclass
class Utilization:
    """Utilization at one instant."""

    elements: np.ndarray                 # (E,) von Mises / limit (zeros when no stress limit)
    grasps: dict[str, float]             # grasp force / limit
    max_value: float
    max_where: str                       # "element 12 at (x, y, z)" or "grasp left"
    events: list[str] = field(default_factory=list)


def utilization(obj: FEObject, x: np.ndarray, R: np.ndarray | None = None,
                grasp_forces: dict[str, np.ndarray] | None = None, t: float | None = None) -> Utilization:
    """Utilization of the object at positions ``x`` (N,3) [m] (and nodal rotations R for beams).

    Parameters
    ----------
    grasp_forces : {grasp name: wrench (6,) or force (3,)} the grasp exerts on the object [N].
    t : optional sim time [s], only used in event texts.
    """
    lim = obj.spec.limits
    elem = np.zeros(len(obj.cells))
    if lim.von_mises is not None:
        vm = obj.group.von_mises(x, R) if obj.dofs_per_node == 6 else obj.group.von_mises(x)
        elem = vm / lim.von_mises
    grasps = {}
    if lim.grasp_force is not None and grasp_forces:
        grasps = {n: float(np.linalg.norm(np.asarray(f)[:3])) / lim.grasp_force for n, f in grasp_forces.items()}
    best, where = 0.0, "nowhere"
    if elem.size and elem.max() > best:
        k = int(np.argmax(elem))
        c = x[obj.cells[k]].mean(axis=0)
        best, where = float(elem[k]), f"element {k} at ({c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}) m"
    for n, u in grasps.items():
        if u > best:
            best, where = u, f"grasp {n}"
    when = "" if t is None else f"t={t:.3f} s: "
    events = []
    over = np.flatnonzero(elem > 1.0)
    if over.size:
        events.append(f"{when}von Mises limit exceeded in {over.size} element(s), max utilization "
                      f"{elem.max():.3f} (element {int(np.argmax(elem))})")
    events += [f"{when}grasp force limit exceeded at grasp {n} (utilization {u:.3f})"
               for n, u in grasps.items() if u > 1.0]
    return Utilization(elem, grasps, best, where, events)
