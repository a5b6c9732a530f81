"""Packaging for a ROS install: every package's package.xml (rosdep keys) and setup.py (pip requirements)
declare exactly what its code imports, by the README's table "Packaging and dependencies"."""

from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET

import pytest

from conftest import ROOT

PACKAGES = ["mm_dynamics", "mm_object_fem", "mm_controller", "mm_sim"]


def readme_table() -> dict[str, tuple[str, str]]:
    """import → (rosdep key, pip requirement) from the README."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Packaging and dependencies"):]
    section = section[:section.index("\n## ", 5)]
    rows = re.findall(r"^\| `([^`]+)` \| `([^`]+)` \| `([^`]+)` \|", section, flags=re.M)
    assert len(rows) > 10
    return {imp: (key, pip) for imp, key, pip in rows}


def imports(pkg: str) -> set[str]:
    """Top-level modules the package's code imports (absolute imports, stdlib and itself excluded); mm_sim
    also imports the message packages of its topics by name at run time."""
    mods = set()
    for path in (ROOT / "src" / pkg / pkg).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                mods |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                mods.add(node.module.split(".")[0])
    if pkg == "mm_sim":
        from mm_sim.topics import topic_types

        mods |= {t.split("/")[0] for _, t in topic_types(["mm1"], controller=True)}
    return {m for m in mods if m not in sys.stdlib_module_names and m != pkg}


def setup_requires(pkg: str) -> set[str]:
    tree = ast.parse((ROOT / "src" / pkg / "setup.py").read_text())
    call = next(n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "setup")
    req = next(k.value for k in call.keywords if k.arg == "install_requires")
    return {ast.literal_eval(e) for e in req.elts} - {"setuptools"}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_declares_what_it_imports(pkg):
    table = readme_table()
    used = imports(pkg)
    missing = used - set(table)
    assert not missing, f"{pkg} imports {sorted(missing)}: add them to the README's dependency table"
    xml = ET.parse(ROOT / "src" / pkg / "package.xml").getroot()
    assert xml.findtext("name") == pkg and xml.get("format") == "3"
    declared = {e.text for e in xml.findall("exec_depend")}
    assert declared == {table[m][0] for m in used}, (pkg, sorted(declared ^ {table[m][0] for m in used}))
    assert setup_requires(pkg) == {table[m][1] for m in used}, (pkg, sorted(setup_requires(pkg) ^ {table[m][1] for m in used}))


def test_the_project_refers_to_nothing_outside_itself():
    """README, docs, sources, configs and tests name no file outside the repository and no issue numbers (users
    have neither)."""
    import subprocess

    files = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True, check=True).stdout.split()
    bad = re.compile(r"\.\./shared|NOTES\.md|CATALOG_SPEC|\bissue[- ]?\d+|\(issue\b")
    hits = []
    for name in files:
        path = ROOT / name
        if path.suffix in (".py", ".md", ".yaml", ".yml", ".urdf", ".xml", ".cfg", ".txt") or name == "Makefile":
            for k, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                if bad.search(line) and name != "tests/test_packaging.py":
                    hits.append(f"{name}:{k}: {line.strip()[:80]}")
    assert not hits, "\n".join(hits)


def test_mm_object_fem_uses_only_what_it_declares_from_mm_dynamics():
    """mm_object_fem's package docstring lists what it takes from mm_dynamics; nothing else is imported."""
    import mm_object_fem

    used = set()
    for path in (ROOT / "src" / "mm_object_fem" / "mm_object_fem").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module.startswith("mm_dynamics"):
                used |= {f"{node.module.removeprefix('mm_dynamics.')}.{a.name}" for a in node.names}
            elif isinstance(node, ast.Import):
                assert not any(a.name.startswith("mm_dynamics") for a in node.names), path
    declared = {"errors.ConfigError", "config.Reader", "config.load_yaml", "geometry.skew",
                "kernels._OPTS", "kernels._f8_1", "kernels._f8_2", "kernels._f8_3", "kernels._i8_1",
                "kernels.chordal_mean_rotation_kernel", "kernels.print_cache_report"}
    assert used == declared, sorted(used ^ declared)
    doc = mm_object_fem.__doc__
    for name in declared - {"kernels._f8_1", "kernels._f8_2", "kernels._f8_3", "kernels._i8_1",
                            "kernels.print_cache_report"}:
        assert name.split(".")[-1] in doc, name
