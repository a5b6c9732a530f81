"""Mesh import (gmsh, VTK and every format meshio reads) and VTU/PVD export for ParaView."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from mm_dynamics.errors import ConfigError


def read_tet_mesh(path: Path | str, source: str = "<object>") -> tuple[np.ndarray, np.ndarray]:
    """(nodes (N,3) [m], tets (E,4)) from a mesh file; unused nodes are dropped.

    Errors (unreadable file, no tetra cells) are one-line ``ConfigError`` naming the file.
    """
    import meshio

    path = Path(path)
    if not path.is_file():
        raise ConfigError(source, "mesh.path", f"cannot read mesh {path}: no such file")
    quiet = io.StringIO()
    try:
        with contextlib.redirect_stdout(quiet), contextlib.redirect_stderr(quiet):
            mesh = meshio.read(path)
    except (Exception, SystemExit) as exc:  # meshio raises many types, and exits on ambiguous formats
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() and not isinstance(exc, SystemExit) else ""
        msg = msg or " ".join(quiet.getvalue().split()) or type(exc).__name__
        raise ConfigError(source, "mesh.path", f"cannot read mesh {path}: {msg}") from None
    tets = [c.data for c in mesh.cells if c.type == "tetra"]
    if not tets:
        kinds = sorted({c.type for c in mesh.cells}) or ["none"]
        raise ConfigError(source, "mesh.path", f"{path.name} has no tetra cells (found {', '.join(kinds)})")
    cells = np.vstack(tets).astype(np.int64)
    points = np.asarray(mesh.points, float)
    if points.shape[1] == 2:
        raise ConfigError(source, "mesh.path", f"{path.name} is a 2D mesh")
    used = np.unique(cells)
    remap = -np.ones(len(points), np.int64)
    remap[used] = np.arange(len(used))
    return points[used, :3].copy(), remap[cells]


class VtuSeries:
    """Deformed mesh over time: one ``<stem>_<k>.vtu`` per frame plus ``<stem>.pvd`` indexing them.

    Parameters
    ----------
    directory : output folder (created).
    cells : (E, 2) segments ("line") or (E, 4) tetrahedra ("tetra").
    stem : file name stem.
    """

    def __init__(self, directory: Path | str, cells: np.ndarray, stem: str = "object") -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.cells = np.asarray(cells)
        self.cell_type = "line" if self.cells.shape[1] == 2 else "tetra"
        self.stem = stem
        self.frames: list[tuple[float, str]] = []

    def write(self, t: float, x: np.ndarray, point_data: dict | None = None,
              cell_data: dict | None = None) -> Path:
        """Write one frame at sim time ``t`` [s] with node positions ``x`` (N,3) [m]."""
        import meshio

        name = f"{self.stem}_{len(self.frames):05d}.vtu"
        cd = {k: [np.asarray(v)] for k, v in (cell_data or {}).items()}
        meshio.write(self.dir / name, meshio.Mesh(np.asarray(x, float), [(self.cell_type, self.cells)],
                                                  point_data=point_data or {}, cell_data=cd))
        self.frames.append((float(t), name))
        return self.dir / name

    def close(self) -> Path:
        """Write the PVD collection (ParaView opens it as a time series)."""
        rows = "\n".join(f'    <DataSet timestep="{t:.9g}" part="0" file={quoteattr(f)}/>' for t, f in self.frames)
        pvd = self.dir / f"{self.stem}.pvd"
        pvd.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                       f"{rows}\n  </Collection>\n</VTKFile>\n")
        return pvd
