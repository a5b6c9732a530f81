"""Natural modes of the object in its reference configuration: K0 φ = ω² M0 φ."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from mm_dynamics.errors import ConfigError

from .model import FEObject

RIGID_HZ = 1e-3


@dataclass
class Modes:
    frequencies: np.ndarray  # (n,) [Hz]
    shapes: np.ndarray       # (ndof, n), M-normalized, zeros on clamped DOFs
    types: list[str]


def _principal_axes(nodes: np.ndarray) -> np.ndarray:
    """Columns: the mesh's principal directions, longest first (world axes)."""
    c = nodes - nodes.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    return vt.T


def classify_mode(obj: FEObject, shape: np.ndarray, freq: float) -> str:
    """Rigid / axial / torsion / bending (lateral or vertical) where the shape tells it, else 'mixed'."""
    if abs(freq) < RIGID_HZ:
        return "rigid"
    axes = _principal_axes(obj.nodes0)
    a = axes[:, 0]
    if abs(a[2]) > 0.9:  # long axis vertical: no lateral/vertical distinction
        lateral, vertical = axes[:, 1], axes[:, 2]
    else:
        vertical = np.array([0.0, 0.0, 1.0]) - a[2] * a
        vertical /= np.linalg.norm(vertical)
        lateral = np.cross(vertical, a)
    d = obj.dofs_per_node
    u = shape.reshape(obj.n_nodes, d)[:, :3]
    r = obj.nodes0 - obj.nodes0.mean(axis=0)
    # fit a rigid cross-section motion (translation t, rotation θ) to slices along the long axis
    axial_pos = r @ a
    edges = np.linspace(axial_pos.min(), axial_pos.max() + 1e-12, 21)
    energy = {"axial": 0.0, "bending (lateral)": 0.0, "bending (vertical)": 0.0, "torsion": 0.0}
    for lo, hi in zip(edges[:-1], edges[1:]):
        idx = np.flatnonzero((axial_pos >= lo) & (axial_pos < hi))
        if idx.size == 0:
            continue
        rc = r[idx] - r[idx].mean(axis=0)
        if d == 6:
            t = u[idx].mean(axis=0)
            theta = shape.reshape(obj.n_nodes, 6)[idx, 3:].mean(axis=0)
            sec = obj.group.section  # radius of gyration of the cross-section about the beam axis
            gyr = np.sqrt((sec.Iy + sec.Iz) / sec.area)
        elif idx.size >= 4:
            # u_i ≈ t + θ × rc_i  (least squares, 6 unknowns)
            A = np.zeros((3 * idx.size, 6))
            A[:, :3] = np.tile(np.eye(3), (idx.size, 1))
            for k, (x, y, z) in enumerate(rc):
                A[3 * k:3 * k + 3, 3:] = [[0, z, -y], [-z, 0, x], [y, -x, 0]]
            sol = np.linalg.lstsq(A, u[idx].ravel(), rcond=None)[0]
            t, theta = sol[:3], sol[3:]
            gyr = np.sqrt(np.mean(np.sum((rc - np.outer(rc @ a, a)) ** 2, axis=1)))
        else:
            continue
        w = idx.size
        energy["axial"] += w * (t @ a) ** 2
        energy["bending (lateral)"] += w * (t @ lateral) ** 2
        energy["bending (vertical)"] += w * (t @ vertical) ** 2
        energy["torsion"] += w * (theta @ a * gyr) ** 2
    total = sum(energy.values())
    best = max(energy, key=energy.get)
    return best if total > 0 and energy[best] > 0.6 * total else "mixed"


def natural_modes(obj: FEObject, n: int = 10, clamp: str | None = None) -> Modes:
    """First ``n`` natural frequencies [Hz] (free-free, or with a grasp region clamped)."""
    K = obj.group.stiffness_matrix().tocsr()
    M = obj.M.tocsr()
    keep = np.arange(obj.ndof)
    if clamp is not None:
        if clamp not in obj.grasp_nodes:
            raise ConfigError(obj.spec.source, "grasps",
                              f"no grasp region {clamp!r} (have {', '.join(obj.grasp_nodes) or 'none'})")
        d = obj.dofs_per_node
        fixed = (obj.grasp_nodes[clamp][:, None] * d + np.arange(d)[None, :]).ravel()
        keep = np.setdiff1d(keep, fixed)
    Kr, Mr = K[keep][:, keep], M[keep][:, keep]
    n = min(n, len(keep) - 1)
    if len(keep) <= 1500:
        w2, vec = sla.eigh(Kr.toarray(), Mr.toarray(), subset_by_index=(0, n - 1))
    else:
        # shift-invert about a small negative shift: finds rigid (ω² = 0) and the lowest elastic modes
        shift = -1e-3 * abs(Kr.diagonal()).mean() / max(abs(Mr.diagonal()).mean(), 1e-30)
        w2, vec = spla.eigsh(Kr.tocsc(), k=n, M=Mr.tocsc(), sigma=shift, which="LM")
        order = np.argsort(w2)
        w2, vec = w2[order], vec[:, order]
    freqs = np.sign(w2) * np.sqrt(np.abs(w2)) / (2 * np.pi)
    shapes = np.zeros((obj.ndof, len(freqs)))
    shapes[keep] = vec
    types = [classify_mode(obj, shapes[:, i], freqs[i]) for i in range(len(freqs))]
    return Modes(freqs, shapes, types)
