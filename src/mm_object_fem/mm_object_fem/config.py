"""Object YAML: mesh, material, damping, handling limits and grasp regions (README, "Object files").

Schema::

    object: polymer_beam
    description: free text                      # optional
    mesh:
      kind: beam                                # beam | box | cylinder | file
      length: 2.0                               # beam/cylinder [m]; the object frame is centered on the mesh
      elements: 40                              # beam: number of frame elements
      section: {shape: rectangle, width: 0.10, height: 0.05}   # beam; or {shape: circle, radius: r}
      # box: {size: [lx, ly, lz], divisions: [nx, ny, nz]}; cylinder: {radius, length, divisions: [nr, na, nl]}
      # file: {path: part.msh}  (gmsh / VTK / any meshio format with tetra cells; relative to this file)
    material:
      young: 0.5e9                              # E [Pa] (> 0)
      poisson: 0.4                              # ν (−1 < ν < 0.5)
      density: 1100.0                           # ρ [kg/m³] (> 0)
      damping: {alpha: 0.0, beta: 2.0e-4}       # Rayleigh α [1/s], β [s] on the deformation rate only
    mass: consistent                            # consistent | lumped
    limits:                                     # handling limits; any subset
      von_mises: 0.4e6                          # [Pa]
      grasp_force: 150.0                        # [N] per grasp (magnitude of the grasp force)
    grasps:                                     # operational points P of Tanner 2001 §4
      - {name: left, point: [-0.6, 0.0, 0.0], radius: 0.06}   # object frame [m]; nodes within radius
    integration: {rho_inf: 0.8}                 # generalized-α spectral radius at infinity, 0 ≤ ρ∞ ≤ 1
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mm_dynamics.config import Reader, load_yaml
from mm_dynamics.errors import ConfigError

from .elements.material import check_material


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material with deformation-rate Rayleigh damping."""

    young: float
    poisson: float
    density: float
    alpha: float = 0.0
    beta: float = 0.0


@dataclass(frozen=True)
class Limits:
    """Handling limits: utilization = value / limit, an exceedance (> 1) is an event."""

    von_mises: float | None = None   # [Pa]
    grasp_force: float | None = None  # [N]


@dataclass(frozen=True)
class GraspRegion:
    name: str
    point: tuple[float, float, float]  # object frame [m]
    radius: float                      # [m]


@dataclass(frozen=True)
class MeshSpec:
    kind: str
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    source: str
    mesh: MeshSpec
    material: Material
    lumped_mass: bool
    limits: Limits
    grasps: tuple[GraspRegion, ...]
    rho_inf: float


def _mesh_spec(r: Reader, base: Path) -> MeshSpec:
    kind = r.string("kind", choices=("beam", "box", "cylinder", "file"))
    p: dict = {}
    if kind == "beam":
        p["length"] = r.number("length", positive=True)
        n = r.raw("elements")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise r.error("elements", f"expected a positive integer, got {n!r}")
        p["elements"] = n
        p["axis"] = r.string("axis", "x", choices=("x", "y", "z"))
        s = r.child("section")
        shape = s.string("shape", choices=("rectangle", "circle", "tube"))
        p["shape"] = shape
        if shape == "rectangle":
            p["width"] = s.number("width", positive=True)
            p["height"] = s.number("height", positive=True)
        elif shape == "circle":
            p["radius"] = s.number("radius", positive=True)
        else:
            p["outer"] = s.number("outer", positive=True)
            p["inner"] = s.number("inner", nonnegative=True)
            if p["inner"] >= p["outer"]:
                raise s.error("inner", "must be smaller than outer")
        s.finish()
    elif kind == "box":
        p["size"] = r.vector("size", 3)
        div = r.raw("divisions")
        if not (isinstance(div, list) and len(div) == 3 and all(isinstance(d, int) and not isinstance(d, bool)
                                                                and d >= 1 for d in div)):
            raise r.error("divisions", f"expected 3 positive integers, got {div!r}")
        if min(p["size"]) <= 0:
            raise r.error("size", "all sizes must be positive")
        p["divisions"] = tuple(div)
    elif kind == "cylinder":
        p["radius"] = r.number("radius", positive=True)
        p["length"] = r.number("length", positive=True)
        div = r.raw("divisions")
        if not (isinstance(div, list) and len(div) == 3 and all(isinstance(d, int) and not isinstance(d, bool)
                                                                and d >= 1 for d in div)):
            raise r.error("divisions", f"expected 3 positive integers [radial, around, length], got {div!r}")
        p["divisions"] = tuple(div)
        p["axis"] = r.string("axis", "x", choices=("x", "y", "z"))
    else:
        path = (base / r.string("path")).resolve()
        p["path"] = path
    r.finish()
    return MeshSpec(kind, p)


def object_spec_from_dict(data: dict, source: str, base_dir: Path) -> ObjectSpec:
    """Validate an object mapping (see module docstring)."""
    r = Reader(data, source)
    name = r.string("object")
    r.raw("description", None)
    mesh = _mesh_spec(r.child("mesh"), base_dir)
    m = r.child("material")
    try:
        young, poisson, density = check_material(m.number("young"), m.number("poisson"), m.number("density"))
    except ValueError as exc:
        key, msg = str(exc).split(": ", 1)
        raise m.error(key, msg) from None
    d = m.child("damping", {})
    alpha = d.number("alpha", 0.0, nonnegative=True)
    beta = d.number("beta", 0.0, nonnegative=True)
    d.finish()
    m.finish()
    lumped = r.string("mass", "consistent", choices=("consistent", "lumped")) == "lumped"
    lim = r.child("limits", {})
    limits = Limits(lim.number("von_mises", None, positive=True), lim.number("grasp_force", None, positive=True))
    lim.finish()
    grasps = []
    for g in (r.children("grasps") if r.has("grasps") else []):
        grasps.append(GraspRegion(g.string("name"), g.vector("point", 3), g.number("radius", positive=True)))
        g.finish()
    names = [g.name for g in grasps]
    if len(set(names)) != len(names):
        raise ConfigError(source, "grasps", "grasp names must be unique")
    integ = r.child("integration", {})
    rho_inf = integ.number("rho_inf", 0.8)
    if not 0.0 <= rho_inf <= 1.0:
        raise integ.error("rho_inf", f"must be in [0, 1], got {rho_inf}")
    integ.finish()
    r.finish()
    return ObjectSpec(name, source, mesh, Material(young, poisson, density, alpha, beta), lumped, limits,
                      tuple(grasps), rho_inf)


def load_object_spec(path: Path | str) -> ObjectSpec:
    """Load and validate an object file; errors are one-line ``FILE: KEY: reason``."""
    path = Path(path)
    return object_spec_from_dict(load_yaml(path), str(path), path.parent)
