"""Numba cache refresh: a cached caller is recompiled when a callee in another file changes."""

import importlib
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numba
from numba.core.dispatcher import Dispatcher
from packaging.version import Version

import cptlogs
from cptlogs import replay, sim
from cptlogs.jit.cache import refresh

ROOT = Path(__file__).resolve().parents[3]

SCRIPT = """
import sys
from cptlogs.jit.cache import refresh
if sys.argv[1] == "refresh":
    refresh(("jitpkg.callee", "jitpkg.caller"))
from jitpkg.caller import f
print(f())
"""


def _callee(pkg, value):
    (pkg / "callee.py").write_text(
        f"import numba\n\n\n@numba.njit(cache=True)\ndef g():\n    return {value}\n")


def _run(tmp_path, mode):
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", SCRIPT, mode], cwd=tmp_path, env=env,
                         capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_refresh_recompiles_after_a_callee_changes(tmp_path):
    pkg = tmp_path / "jitpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "caller.py").write_text("import numba\n\nfrom jitpkg.callee import g\n\n\n"
                                   "@numba.njit(cache=True)\ndef f():\n    return g()\n")
    _callee(pkg, 1)
    assert _run(tmp_path, "plain") == "1"
    _callee(pkg, 22)
    assert _run(tmp_path, "plain") == "1"  # numba alone keeps the stale caller
    assert _run(tmp_path, "refresh") == "22"
    assert _run(tmp_path, "refresh") == "22"


def test_the_replay_and_simulator_kernels_are_stamped():
    # importing sim has refreshed (and stamped) its kernels, a replay's first check the
    # replay's
    replay.kernels_stale()
    assert refresh(replay.kernel_modules()) is False
    assert refresh(sim.KERNEL_MODULES) is False


def _kernel_modules() -> dict[str, ModuleType]:
    """Every module of cptlogs and sim that defines a cached compiled function."""
    found = {}
    for package in (cptlogs, sim):
        for info in pkgutil.walk_packages(package.__path__, f"{package.__name__}."):
            module = importlib.import_module(info.name)
            if any(isinstance(obj, Dispatcher) and obj.__module__ == info.name
                   and type(obj._cache).__name__ != "NullCache"
                   for obj in vars(module).values()):
                found[info.name] = module
    return found


def _kernel_imports(module: ModuleType, kernels: dict[str, ModuleType]) -> set[str]:
    """The other kernel modules whose compiled functions ``module``'s kernels can call:
    those it imports as modules or whose dispatchers it imports by name."""
    names = set()
    for obj in vars(module).values():
        if isinstance(obj, ModuleType) and obj.__name__ in kernels:
            names.add(obj.__name__)
        elif isinstance(obj, Dispatcher) and obj.__module__ in kernels:
            names.add(obj.__module__)
    return names - {module.__name__}


def test_every_kernel_that_calls_another_file_is_in_a_refreshed_group():
    """A cached kernel calling a kernel of another file goes stale when that file changes
    unless both are in one group that jitcache.refresh hashes: the groups are complete."""
    kernels = _kernel_modules()
    groups = [set(replay.kernel_modules()), set(sim.KERNEL_MODULES)]
    assert {"cptlogs.replay.siz", "cptlogs.sim.kernel"} <= set(kernels)  # the walk finds kernels
    for name, module in kernels.items():
        callees = _kernel_imports(module, kernels)
        if callees:
            assert any({name, *callees} <= group for group in groups), (name, callees)
    for group in groups:
        assert group <= set(kernels) | {"cptlogs.sim.rng"}, group - set(kernels)
    assert set(kernels) - groups[1] <= {m for m in kernels if not _kernel_imports(
        kernels[m], kernels)}  # a kernel outside every group calls no other file's


def test_numba_is_pinned_to_the_tested_minor_version():
    """jitcache reads numba's Dispatcher._cache, which is not public: pyproject.toml pins
    numba to the minor version the tests run on."""
    pinned = re.search(r'"numba>=([\d.]+),<([\d.]+)"',
                       (ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert pinned, "numba is not pinned in pyproject.toml"
    installed = Version(numba.__version__)
    assert Version(pinned[1]) <= installed < Version(pinned[2])
