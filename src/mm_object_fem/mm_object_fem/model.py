"""The deformable object: mesh + element group + mass + gravity + grasp regions (Tanner 2001 §3, eq. 22).

The object frame ``object`` is the mesh's own frame (generated meshes are centered on the
origin with their long axis along the configured axis).  ``build_object(spec, pose)`` places the
object in ``world``: the reference nodes, grasp points and the beams' section "up" direction are
mapped by the pose (R, p), so every later quantity (M0, K0, grasp wrenches) is in world axes.  M0 = Σ Mᵉ (Mᵉ = ∫ρNᵀN dV),
K0 = Σ Kᵉ (Kᵉ = ∫BᵀEB dV) are assembled by the element group; the seed's damping
Cᵉ = ∫μNᵀN dV is the mass-proportional part α M of the Rayleigh damping α M + β K, applied
to the deformation rate only (elements/base.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from mm_dynamics.errors import ConfigError

from .config import ObjectSpec, load_object_spec

GRAVITY = np.array([0.0, 0.0, -9.81])


def _build_mesh(spec: ObjectSpec):
    """(nodes (N,3), cells, kind) from the mesh section."""
    from . import meshes

    p = spec.mesh.params
    kind = spec.mesh.kind
    if kind == "beam":
        nodes, cells = meshes.beam_line(p["length"], p["elements"], axis=p["axis"])
        return nodes, cells, "beam"
    if kind == "box":
        nodes, cells = meshes.box_tets(size=p["size"], divisions=p["divisions"])
        return nodes, cells, "tet"
    if kind == "cylinder":
        nr, na, nl = p["divisions"]
        nodes, cells = meshes.cylinder_tets(p["radius"], p["length"], nr, na, nl, axis=p["axis"])
        return nodes, cells, "tet"
    from .mesh_io import read_tet_mesh

    nodes, cells = read_tet_mesh(p["path"], spec.source)
    return nodes, cells, "tet"


def _section(spec: ObjectSpec):
    from .elements.sections import CircularSection, RectangularSection, TubeSection

    p = spec.mesh.params
    if p["shape"] == "rectangle":
        return RectangularSection(p["width"], p["height"])
    if p["shape"] == "circle":
        return CircularSection(p["radius"])
    return TubeSection(p["outer"], p["inner"])


@dataclass
class FEObject:
    """Constant description of one deformable object (build with :func:`build_object`)."""

    spec: ObjectSpec
    nodes0: np.ndarray        # (N, 3) reference node positions, object frame [m]
    cells: np.ndarray         # (E, 2) segments or (E, 4) tetrahedra
    kind: str                 # "beam" | "tet"
    group: object             # ElementGroup
    M: sp.csr_matrix          # (ndof, ndof) mass matrix [kg, kg m²]
    grasp_nodes: dict[str, np.ndarray]
    grasp_points: dict[str, np.ndarray]   # grasp point of each region, same frame as nodes0 [m]
    pose: tuple[np.ndarray, np.ndarray] = (np.eye(3), np.zeros(3))  # world ← object (R, p) of nodes0

    @cached_property
    def pose_weights(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(w (N,), c0 (3,), ℓ²) of :func:`object_pose`: the nodes' lumped translational masses (row sums of M)
        normalized to 1, the reference mass center [m] and the mean squared node distance from it [m²]."""
        t = self.translation_dofs().ravel()
        w = np.asarray(self.M[t][:, t].sum(axis=1)).reshape(-1, 3)[:, 0]
        w = w / w.sum()
        c0 = w @ self.nodes0
        return w, c0, float(w @ ((self.nodes0 - c0) ** 2).sum(axis=1))

    @property
    def dofs_per_node(self) -> int:
        return self.group.dofs_per_node

    @property
    def n_nodes(self) -> int:
        return len(self.nodes0)

    @property
    def ndof(self) -> int:
        return self.n_nodes * self.dofs_per_node

    def translation_dofs(self) -> np.ndarray:
        """(N, 3) indices of the translational DOFs of every node."""
        d = self.dofs_per_node
        return (np.arange(self.n_nodes)[:, None] * d + np.arange(3)[None, :])

    def gravity_force(self, g: np.ndarray = GRAVITY) -> np.ndarray:
        """Consistent nodal gravity load M·(g on every translational DOF) [N]: exact ∫ρNᵀg dV."""
        field = np.zeros(self.ndof)
        field[self.translation_dofs()] = g
        return self.M @ field

    def total_mass(self) -> float:
        """Total mass [kg] from the translational block of M (equals ρV)."""
        ones = np.zeros(self.ndof)
        ones[self.translation_dofs()[:, 0]] = 1.0
        return float(ones @ (self.M @ ones))

    def damping_matrix(self) -> sp.csr_matrix:
        """Damping matrix C0 in the reference configuration: the tangent of the deformation-rate
        Rayleigh damping (α M + β K on the co-rotated deformation rate, elements/base.py), so rigid
        motion is not damped."""
        m = self.spec.material
        zero = np.zeros((self.n_nodes, 3))
        R = np.tile(np.eye(3), (self.n_nodes, 1, 1)) if self.dofs_per_node == 6 else None
        w = zero if self.dofs_per_node == 6 else None
        return self.group.internal_forces(self.nodes0, zero, R, w, alpha=m.alpha, beta=m.beta, tangent=True).C.tocsr()


def _select_grasps(spec: ObjectSpec, nodes: np.ndarray) -> dict[str, np.ndarray]:
    """Grasp node sets, selected in the object frame."""
    out = {}
    for i, g in enumerate(spec.grasps):
        dist = np.linalg.norm(nodes - np.asarray(g.point), axis=1)
        idx = np.flatnonzero(dist <= g.radius)
        if idx.size == 0:
            raise ConfigError(spec.source, f"grasps[{i}]",
                              f"grasp {g.name!r} has no nodes within {g.radius} m of {list(g.point)} "
                              f"(nearest node {dist.min():.4g} m away)")
        out[g.name] = idx
    return out


def build_object(spec: ObjectSpec, pose: tuple[np.ndarray, np.ndarray] | None = None) -> FEObject:
    """Mesh, element group and mass matrix for ``spec``; bad meshes raise ConfigError naming the item.

    pose : optional (R (3,3), p (3,)) world ← object placement of the reference configuration [m];
        default: object frame = world.
    """
    from .meshes import check_connected

    mat = spec.material
    R, p = (np.eye(3), np.zeros(3)) if pose is None else (np.asarray(pose[0], float), np.asarray(pose[1], float))
    try:
        nodes_obj, cells, kind = _build_mesh(spec)
        check_connected(len(nodes_obj), cells)
        grasp_nodes = _select_grasps(spec, nodes_obj)
        nodes = nodes_obj @ R.T + p
        if kind == "beam":
            from .elements.beam import CorotationalBeams

            group = CorotationalBeams(nodes, cells, _section(spec), mat.young, mat.poisson, mat.density,
                                      up=R @ np.array([0.0, 0.0, 1.0]))
        else:
            from .elements.tet import CorotationalTets

            group = CorotationalTets(nodes, cells, mat.young, mat.poisson, mat.density)
    except ValueError as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(spec.source, "mesh", str(exc)) from None
    M = group.mass_matrix(lumped=spec.lumped_mass).tocsr()
    points = {g.name: R @ np.asarray(g.point, float) + p for g in spec.grasps}
    return FEObject(spec, nodes, cells, kind, group, M, grasp_nodes, points, (R, p))


def load_object(path: Path | str) -> FEObject:
    """Load an object file and build it."""
    return build_object(load_object_spec(path))


def object_pose(obj: FEObject, x: np.ndarray, R_nodes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Pose of the object in the deformed configuration x (N,3): (p (3,), R (3,3), world ← reference).

    p is the mass center (the translational mass of M is exact for linear fields) and R the best-fit
    rotation of the nodes about it relative to the reference (mass-weighted Kabsch / polar
    decomposition), so a rigid motion of the reference gives back exactly that motion.  For frame
    elements pass the nodal rotations ``R_nodes``: they fix the rotation about a straight beam's axis
    (weighted by the mean squared node distance, so positions and rotations count alike).
    """
    w, c0, ell2 = obj.pose_weights
    c = w @ x
    H = ((obj.nodes0 - c0) * w[:, None]).T @ (x - c)
    if R_nodes is not None:
        H = H + ell2 * np.einsum("n,nji->ij", w, R_nodes)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return c, R
