"""Imports point one way, cli -> sim -> cptlogs: the library (cptlogs/) never imports the
simulator (sim/, installed as cptlogs.sim) or the command line (cli/, cptlogs.cli), and the
simulator never imports the command line; nothing imports the old top-level ``sim`` or
``cli``.  Checked by parsing every import (at the top or inside a function) and every
``"module:attribute"`` string."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = {"cptlogs": 0, "sim": 1, "cli": 2}
"""Each source folder's layer: a module may import its own layer or a lower one."""
REFERENCE = re.compile(r"cptlogs(?:\.\w+)+(?::\w+)?")


def layer_of(module: str) -> int:
    """The layer of an imported module (``cptlogs.sim.run``: 1); -1 outside cptlogs."""
    parts = module.split(".")
    if parts[0] != "cptlogs":
        return -1
    return LAYERS.get(parts[1], 0) if len(parts) > 1 else 0


def imported(path: Path) -> list[tuple[int, str]]:
    """Every absolute module ``path`` imports or names as ``"module:attribute"``, with its
    line, in line order."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module))
            found += [(node.lineno, f"{node.module}.{a.name}") for a in node.names
                      if node.module == "cptlogs" and a.name in LAYERS]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and REFERENCE.fullmatch(node.value):
            found.append((node.lineno, node.value.partition(":")[0]))
    return sorted(found)


def violations(path: Path, layer: int) -> list[str]:
    """The imports of ``path`` (a module of ``layer``) that point the wrong way."""
    bad = []
    for line, module in imported(path):
        top = module.split(".")[0]
        if top in ("sim", "cli"):
            bad.append(f"{path.name}:{line}: {module} (the old top-level name; "
                       f"cptlogs.{module})")
        elif layer_of(module) > layer:
            bad.append(f"{path.name}:{line}: {module}")
    return bad


@pytest.mark.parametrize("folder", sorted(LAYERS))
def test_imports_point_one_way(folder):
    found = [f"{folder}/{v}" for path in sorted((ROOT / folder).rglob("*.py"))
             for v in violations(path, LAYERS[folder])]
    assert found == []


def test_tests_and_benchmarks_use_the_installed_names():
    found = [f"{path.relative_to(ROOT)}:{v}" for folder in ("tests", "benchmarks", "docs",
                                                            "data_samples")
             for path in sorted((ROOT / folder).rglob("*.py"))
             if "data" not in path.relative_to(ROOT).parts[1:2]
             for v in violations(path, max(LAYERS.values())) if "old top-level" in v]
    assert found == []


OLD = "sim"
"""The old top-level name, spelt apart so that a rewrite of the old imports leaves it."""


def test_the_check_sees_every_wrong_way(tmp_path):
    sample = tmp_path / "m.py"
    sample.write_text("import numpy\nfrom cptlogs.geo import LocalFrame\n"
                      "def f():\n    from cptlogs.sim.run import run\n"
                      "    from cptlogs import cli\n"
                      f"KIND = 'cptlogs.cli.main:main'\nimport {OLD}.run as r\n")
    assert violations(sample, LAYERS["cptlogs"]) == [
        "m.py:4: cptlogs.sim.run", "m.py:5: cptlogs.cli",
        "m.py:6: cptlogs.cli.main",
        f"m.py:7: {OLD}.run (the old top-level name; cptlogs.{OLD}.run)"]
    assert violations(sample, LAYERS["sim"]) == [
        "m.py:5: cptlogs.cli", "m.py:6: cptlogs.cli.main",
        f"m.py:7: {OLD}.run (the old top-level name; cptlogs.{OLD}.run)"]
