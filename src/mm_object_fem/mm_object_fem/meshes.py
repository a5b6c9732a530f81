"""Structured mesh generators for the deformable object (world axes, metres).

Every volume generator returns ``(nodes, tets)`` with ``nodes`` (N, 3) float [m] and ``tets``
(E, 4) int, every tetrahedron positively oriented:
``det[x1 - x0, x2 - x0, x3 - x0] > 0`` (its volume is one sixth of that).  The meshes are
conforming (neighbouring tets share whole faces), so they can be fed straight into
:class:`mm_object_fem.elements.tet.CorotationalTets`.

``beam_line`` returns ``(nodes, segments)`` for frame elements.  ``check_connected`` and
``boundary_faces`` are small topology helpers used for input validation and for finding
the surface (grasp regions, contact, plotting).
"""

from __future__ import annotations

from itertools import permutations
from typing import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

__all__ = [
    "box_tets",
    "cylinder_tets",
    "beam_line",
    "check_connected",
    "boundary_faces",
    "signed_volumes",
]

_AXES = {"x": 0, "y": 1, "z": 2}


def signed_volumes(nodes: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes (E,) [m³] of tetrahedra; positive for positive orientation."""
    p = np.asarray(nodes, dtype=float)[np.asarray(tets)]
    d = p[:, 1:] - p[:, :1]
    return np.einsum("ei,ei->e", d[:, 0], np.cross(d[:, 1], d[:, 2])) / 6.0


def _orient(nodes: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Swap the last two nodes of negatively oriented tets (returns a new array)."""
    tets = np.array(tets, dtype=np.int64)
    neg = signed_volumes(nodes, tets) < 0.0
    tets[neg, 2], tets[neg, 3] = tets[neg, 3].copy(), tets[neg, 2].copy()
    return tets


def _axis_permutation(axis: str) -> np.ndarray:
    """Column order that maps local (along, across1, across2) to world axes.

    Cyclic, hence a proper rotation: orientation of the tets is preserved.
    """
    if axis not in _AXES:
        raise ValueError(f"axis: must be 'x', 'y' or 'z' (got {axis!r})")
    a = _AXES[axis]
    # local column c goes to world axis (a + c) % 3
    perm = np.empty(3, dtype=int)
    for c in range(3):
        perm[(a + c) % 3] = c
    return perm


def _positive_int(name: str, value, minimum: int = 1) -> int:
    if int(value) != value or int(value) < minimum:
        raise ValueError(f"{name}: must be an integer >= {minimum} (got {value!r})")
    return int(value)


def _positive_float(name: str, value) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name}: must be a positive finite length [m] (got {value!r})")
    return value


# Kuhn (Freudenthal) split of the unit cube into 6 tets along the 000-111 diagonal: for
# each ordering of the axes, walk 000 -> +e_p0 -> +e_p1 -> 111.  Translation invariant, so
# every shared square face is cut along the same diagonal from both sides (conforming).
def _kuhn_corners() -> np.ndarray:
    tets = []
    for p in permutations(range(3)):
        c = np.zeros(3, dtype=int)
        path = [c.copy()]
        for ax in p:
            c[ax] = 1
            path.append(c.copy())
        tets.append(path)
    return np.array(tets)  # (6, 4, 3) corner bits


def _five_corners(parity: int) -> np.ndarray:
    """Five-tet split; parity 0 keeps the tet on the odd corners {100, 010, 001, 111}."""
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    odd = corners[corners.sum(1) % 2 == 1 - parity]     # tips of the central tet
    even = corners[corners.sum(1) % 2 == parity]         # corners cut off
    tets = [odd]
    for c in even:
        nb = odd[np.abs(odd - c).sum(1) == 1]            # its three edge neighbours
        tets.append(np.vstack([c[None], nb]))
    return np.array(tets)  # (5, 4, 3)


def box_tets(size: Sequence[float] = (1.0, 1.0, 1.0), divisions: Sequence[int] = (1, 1, 1),
             center: Sequence[float] = (0.0, 0.0, 0.0), split: int = 6
             ) -> tuple[np.ndarray, np.ndarray]:
    """Structured tetrahedral mesh of a box.

    Parameters
    ----------
    size : (lx, ly, lz) [m]
        Edge lengths along world x, y, z.
    divisions : (nx, ny, nz)
        Number of hexahedral cells along each axis; every cell is split into tets.
    center : (3,) [m]
        Box centre in world coordinates.
    split : {6, 5}
        6: Kuhn split (6 tets per cell along the cell's 000-111 diagonal, identical in all
        cells); 5: one central tet plus 4 corner tets, mirrored in alternate cells so that the
        face diagonals match.  Both are conforming.

    Returns
    -------
    nodes : (N, 3) float [m], N = (nx+1)(ny+1)(nz+1); node (i, j, k) has index
        ``(i * (ny+1) + j) * (nz+1) + k``.
    tets : (E, 4) int64, E = split * nx * ny * nz, positively oriented.
    """
    size = np.array([_positive_float("size", s) for s in size])
    if size.shape != (3,):
        raise ValueError("size: must be (lx, ly, lz)")
    div = np.array([_positive_int("divisions", n) for n in divisions])
    if div.shape != (3,):
        raise ValueError("divisions: must be (nx, ny, nz)")
    if split not in (5, 6):
        raise ValueError(f"split: must be 5 or 6 (got {split!r})")
    center = np.asarray(center, dtype=float).reshape(3)

    nx, ny, nz = div
    axes = [np.linspace(-0.5 * size[a], 0.5 * size[a], div[a] + 1) + center[a] for a in range(3)]
    gx, gy, gz = np.meshgrid(*axes, indexing="ij")
    nodes = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])

    def nid(i, j, k):
        return (i * (ny + 1) + j) * (nz + 1) + k

    ci, cj, ck = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    ci, cj, ck = ci.ravel(), cj.ravel(), ck.ravel()
    if split == 6:
        pattern = _kuhn_corners()
        t = nid(ci[:, None, None] + pattern[None, :, :, 0], cj[:, None, None] + pattern[None, :, :, 1],
                ck[:, None, None] + pattern[None, :, :, 2])
        tets = t.reshape(-1, 4)
    else:
        parity = (ci + cj + ck) % 2
        out = np.empty((ci.size, 5, 4), dtype=np.int64)
        for par in (0, 1):
            m = parity == par
            pattern = _five_corners(par)
            out[m] = nid(ci[m, None, None] + pattern[None, :, :, 0], cj[m, None, None] + pattern[None, :, :, 1],
                         ck[m, None, None] + pattern[None, :, :, 2])
        tets = out.reshape(-1, 4)
    return nodes, _orient(nodes, tets)


def _disk_triangulation(radius: float, n_radial: int, n_around: int) -> tuple[np.ndarray, np.ndarray]:
    """Centre node plus ``n_radial`` rings of ``n_around`` nodes; fan and quad-split triangles."""
    r = radius * np.arange(1, n_radial + 1) / n_radial
    th = 2.0 * np.pi * np.arange(n_around) / n_around
    pts = np.vstack([[0.0, 0.0], np.column_stack([np.repeat(r, n_around) * np.tile(np.cos(th), n_radial),
                                                  np.repeat(r, n_around) * np.tile(np.sin(th), n_radial)])])

    def ring(k, j):  # ring k = 1..n_radial
        return 1 + (k - 1) * n_around + (j % n_around)

    tris = [[0, ring(1, j), ring(1, j + 1)] for j in range(n_around)]
    for k in range(1, n_radial):
        for j in range(n_around):
            a, b, c, d = ring(k, j), ring(k, j + 1), ring(k + 1, j + 1), ring(k + 1, j)
            if j % 2 == 0:
                tris += [[a, b, c], [a, c, d]]
            else:
                tris += [[a, b, d], [b, c, d]]
    return pts, np.array(tris, dtype=np.int64)


def cylinder_tets(radius: float, length: float, n_radial: int = 2, n_around: int = 12, n_length: int = 8,
                  axis: str = "x", center: Sequence[float] = (0.0, 0.0, 0.0)
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Tetrahedral mesh of a solid circular cylinder.

    The cross-section is a disk triangulation (a centre node and ``n_radial`` equally spaced
    rings of ``n_around`` nodes); it is extruded in ``n_length`` layers and each triangular
    prism is cut into 3 tets by the vertex-index rule (on the quad between section nodes
    u < v the diagonal joins u on the lower layer to v on the upper one), which makes
    neighbouring prisms conforming.  The polygonal section has area
    ``n_around/2 · R² sin(2π/n_around)`` (slightly below πR²).

    Parameters
    ----------
    radius, length : [m]
    n_radial : rings of nodes from the axis to the surface (>= 1)
    n_around : nodes per ring (>= 3)
    n_length : layers along the axis (>= 1)
    axis : {'x', 'y', 'z'}
        World axis of the cylinder; the cylinder spans ``center ± length/2`` along it.
    center : (3,) [m]

    Returns
    -------
    nodes : (N, 3) [m], N = (1 + n_radial n_around)(n_length + 1)
    tets : (E, 4) int64, E = 3 n_around (2 n_radial - 1) n_length, positively oriented.
    """
    radius = _positive_float("radius", radius)
    length = _positive_float("length", length)
    n_radial = _positive_int("n_radial", n_radial)
    n_around = _positive_int("n_around", n_around, 3)
    n_length = _positive_int("n_length", n_length)
    perm = _axis_permutation(axis)
    center = np.asarray(center, dtype=float).reshape(3)

    pts, tris = _disk_triangulation(radius, n_radial, n_around)
    tris = np.sort(tris, axis=1)                      # a < b < c (section indices)
    n2 = pts.shape[0]
    s = np.linspace(-0.5 * length, 0.5 * length, n_length + 1)
    local = np.column_stack([np.repeat(s, n2), np.tile(pts[:, 0], n_length + 1), np.tile(pts[:, 1], n_length + 1)])
    nodes = local[:, perm] + center

    lay = np.arange(n_length)[:, None, None] * n2
    a, b, c = tris[None, :, 0:1], tris[None, :, 1:2], tris[None, :, 2:3]
    lo, hi = lay, lay + n2
    t1 = np.concatenate([a + lo, b + lo, c + lo, c + hi], axis=2)
    t2 = np.concatenate([a + lo, b + lo, b + hi, c + hi], axis=2)
    t3 = np.concatenate([a + lo, a + hi, b + hi, c + hi], axis=2)
    tets = np.stack([t1, t2, t3], axis=2).reshape(-1, 4)
    return nodes, _orient(nodes, tets)


def beam_line(length: float, n_elements: int, axis: str = "x",
              center: Sequence[float] = (0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Straight line of 2-node frame elements spanning ``center ± length/2`` along ``axis``.

    Returns
    -------
    nodes : (n_elements + 1, 3) [m], ordered along the axis
    segments : (n_elements, 2) int64, ``[i, i + 1]``
    """
    length = _positive_float("length", length)
    n_elements = _positive_int("n_elements", n_elements)
    if axis not in _AXES:
        raise ValueError(f"axis: must be 'x', 'y' or 'z' (got {axis!r})")
    nodes = np.zeros((n_elements + 1, 3)) + np.asarray(center, dtype=float).reshape(3)
    nodes[:, _AXES[axis]] += np.linspace(-0.5 * length, 0.5 * length, n_elements + 1)
    seg = np.column_stack([np.arange(n_elements), np.arange(1, n_elements + 1)]).astype(np.int64)
    return nodes, seg


def check_connected(n_nodes: int, cells: np.ndarray) -> None:
    """Raise ``ValueError("mesh is disconnected: k components")`` unless the cells connect all nodes.

    Parameters
    ----------
    n_nodes : number of nodes; a node used by no cell is a component of its own.
    cells : (E, k) int node indices (tets, triangles, segments ...).
    """
    cells = np.asarray(cells)
    if cells.ndim != 2 or cells.shape[0] == 0:
        raise ValueError("cells: must be a non-empty (E, k) integer array")
    if cells.min() < 0 or cells.max() >= n_nodes:
        raise ValueError(f"cells: node index out of range [0, {n_nodes})")
    k = cells.shape[1]
    rows = np.repeat(cells[:, 0], k - 1) if k > 1 else cells[:, 0]
    cols = cells[:, 1:].ravel() if k > 1 else cells[:, 0]
    g = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n_nodes, n_nodes))
    n_comp, _ = connected_components(g, directed=False)
    if n_comp != 1:
        raise ValueError(f"mesh is disconnected: {n_comp} components")


# Faces of a positively oriented tet (0, 1, 2, 3), each ordered so that its right-hand
# normal points out of the tet (the face opposite node i is row i).
_TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])


def boundary_faces(tets: np.ndarray) -> np.ndarray:
    """Faces (F, 3) that belong to exactly one tet, ordered with the outward normal.

    For positively oriented tets ``(x1-x0) × (x2-x0)`` of each returned face points out of
    the mesh.  A non-manifold input (a face shared by more than two tets) raises ValueError.
    """
    tets = np.asarray(tets, dtype=np.int64)
    faces = tets[:, _TET_FACES].reshape(-1, 3)
    key = np.sort(faces, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    if cnt.max(initial=0) > 2:
        raise ValueError("tets: a face is shared by more than two tets (non-manifold mesh)")
    return faces[cnt[inv.ravel()] == 1]
