"""Handling limits (Tanner 2001 §1: "handling limitations in order for the objects not to be damaged").

Utilization = value / limit per element (von Mises stress) and per grasp (grasp force
magnitude); the maximum and where it occurs; every value above 1 is an exceedance event.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mm_dynamics.geometry import skew

from .so3 import rotation_exp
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


class StressSensitivity:
    """Element von Mises stress linearized in the grasp wrenches, for the distribution QP's utilization
    constraint (Tanner 2001 §5: the object must not be damaged).

    Quasi-static model at the grasp coordinates (the Guyan condensation of ``grasp.py``): a change ΔG of the
    wrenches the grasps exert on the object (6m, [N, N m], reference axes, about the grasp points) splits
    into a net wrench, which accelerates the object as a rigid body, and a self-equilibrated rest.  With
    inertia relief (the rigid-body acceleration's inertial load M0 Φ ā balances the net part,
    ā = (ΦᵀM0Φ)⁻¹ΦᵀΔG, Φ the rigid motions of the grasp coordinates)

        δP = K0⁺ (I − M0 Φ (ΦᵀM0Φ)⁻¹ Φᵀ) ΔG,    u = Ψ δP,

    K0⁺ the pseudo-inverse on the self-equilibrated wrenches (range K0 = Φ^⊥).  The element stress measures
    (``stress_measures``: linear in the co-rotated deformation and invariant under rigid motion) change by
    Δs = L ΔG, L from central differences of the measures along u at the reference state, so that
    s(G) = s_ref + L (G − G_ref).  Gravity is a body force proportional to mass like the inertial load, so a
    tilt of the object (its weight turning in the reference axes) is covered by the same relief.  Valid well
    below the first grasps-clamped internal mode; the slaves' inertia beyond the Guyan shapes is neglected.

    Build it with :meth:`at_reference` (obj (FEObject), cond (CondensedObject) and the grasp order ``names``
    (the QP's), the reference state (x, R) (e.g. the static start) and G_ref (6m,), the grasp wrenches on the
    object there); the constructor takes what that computes — L (E, k, 6m), s_ref (E, k), G_ref — e.g. as
    saved in a run's start-up.
    """

    def __init__(self, obj: FEObject, L: np.ndarray, s_ref: np.ndarray, G_ref: np.ndarray) -> None:
        self.obj = obj
        lim = obj.spec.limits.von_mises
        if lim is None:
            raise ValueError("the object has no von Mises limit")
        self.limit = float(lim)
        self.L = np.asarray(L, float)
        self.m = self.L.shape[-1] // 6
        self.s_ref = np.asarray(s_ref, float)
        self.G_ref = np.asarray(G_ref, float)

    @classmethod
    def at_reference(cls, obj: FEObject, cond, names: list[str], x: np.ndarray, R: np.ndarray | None,
                     G_ref: np.ndarray) -> "StressSensitivity":
        """The model about the reference state (x, R) with grasp wrenches G_ref (see the class docstring)."""
        m = len(names)
        order = np.concatenate([np.arange(6 * cond.names.index(g), 6 * cond.names.index(g) + 6) for g in names])
        M0, K0 = cond.M0[np.ix_(order, order)], cond.K0[np.ix_(order, order)]
        Psi = np.asarray(cond.Psi)[:, order]
        P = np.array([obj.grasp_points[g] for g in names])
        c = P.mean(axis=0)
        Phi = np.zeros((6 * m, 6))
        for k in range(m):
            Phi[6 * k:6 * k + 3, :3] = np.eye(3)
            Phi[6 * k:6 * k + 3, 3:] = -skew(P[k] - c)
            Phi[6 * k + 3:6 * k + 6, 3:] = np.eye(3)
        relief = np.eye(6 * m) - M0 @ Phi @ np.linalg.solve(Phi.T @ M0 @ Phi, Phi.T)
        U = Psi @ (np.linalg.pinv(K0, rcond=1e-10, hermitian=True) @ relief)   # (ndof, 6m) per unit wrench
        d = obj.dofs_per_node
        size = float(np.ptp(obj.nodes0, axis=0).max())
        group = obj.group
        cols = []
        for j in range(6 * m):
            u = U[:, j].reshape(-1, d)
            amp = np.abs(u[:, :3]).max() / size + (np.abs(u[:, 3:]).max() if d == 6 else 0.0)
            eps = 1e-7 / max(amp, 1e-300)      # wrench step giving ~1e-7 strain-like deformation
            pm = []
            for sgn in (1.0, -1.0):
                xs = x + sgn * eps * u[:, :3]
                Rs = None if d == 3 else np.einsum("nij,njk->nik", rotation_exp(sgn * eps * u[:, 3:]), R)
                pm.append(group.stress_measures(xs, Rs))
            cols.append((pm[0] - pm[1]) / (2.0 * eps))
        return cls(obj, np.stack(cols, axis=-1), group.stress_measures(x, R), G_ref)   # L: (E, k, 6m) ∂s/∂G

    def _to_reference(self, G: np.ndarray, R_o: np.ndarray) -> np.ndarray:
        """Grasp wrenches (6m,) from world axes to the reference axes (R_oᵀ on every 3-block)."""
        return (np.asarray(G, float).reshape(2 * self.m, 3) @ np.asarray(R_o)).ravel()

    def measures_at(self, G: np.ndarray, R_o: np.ndarray) -> np.ndarray:
        """(E, k) the stress measures the model predicts for grasp wrenches G (6m, world axes) on the object
        turned by R_o from the reference."""
        return self.s_ref + self.L @ (self._to_reference(G, R_o) - self.G_ref)

    def linearized(self, G: np.ndarray, R_o: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(vm (E,), A (E, 6m)): the predicted von Mises stress [Pa] at grasp wrenches G (world axes) and its
        gradient in G: vm(G′) ≈ vm + A (G′ − G); A = (∂vm/∂s) L R̄ᵀ with the closed-form ∂vm/∂s of the element
        type (``von_mises_gradient``)."""
        vm, grad = self.obj.group.von_mises_gradient(self.measures_at(G, R_o))   # (E,), (E, k)
        A_ref = np.einsum("ek,ekj->ej", grad, self.L)                           # (E, 6m) reference axes
        E = len(vm)
        return vm, (A_ref.reshape(E, 2 * self.m, 3) @ np.asarray(R_o).T).reshape(E, 6 * self.m)
