"""Shared fixtures: the shipped robot files, built once per test session."""

from __future__ import annotations

import os
import sys

# one BLAS thread, as the mm executables use (mm_sim/__init__.py): the graph-vs-in-process tests compare bits
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
sys.path.insert(0, str(Path(__file__).resolve().parent))


def build(name: str):
    from mm_dynamics.config import load_robot_spec
    from mm_dynamics.model import build_mobile_manipulator

    return build_mobile_manipulator(load_robot_spec(CONFIG / "robots" / f"{name}.yaml"))


@pytest.fixture(scope="session")
def tricycle():
    return build("example1_tricycle")


@pytest.fixture(scope="session")
def tricycle_arm():
    return build("example1_tricycle_arm")


@pytest.fixture(scope="session")
def diff_drive():
    return build("diff_drive_castor")


@pytest.fixture(scope="session")
def ackermann():
    return build("ackermann4")


ALL_ROBOTS = ["example1_tricycle", "example1_tricycle_arm", "diff_drive_castor", "ackermann4"]


def scenario_copy(source: Path, tmp_path: Path, mutate=lambda d: None, name: str = "scenario.yaml") -> Path:
    """A team scenario file rewritten with absolute robot/object paths, changed by ``mutate``, in tmp_path."""
    import yaml

    d = yaml.safe_load(source.read_text())
    if "object" in d:
        d["object"]["file"] = str((source.parent / d["object"]["file"]).resolve())
    for r in d["robots"]:
        r["robot"] = str((source.parent / r["robot"]).resolve())
    mutate(d)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(d))
    return path
