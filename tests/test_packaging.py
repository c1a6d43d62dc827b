"""What ``pip install`` puts into site-packages: one top-level package, ``cptlogs``, with the
simulator (sim/) as ``cptlogs.sim`` and the command line (cli/) as ``cptlogs.cli``, so
another distribution's ``sim`` or ``cli`` package lives beside it untouched."""

import os
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

from cptlogs.imports import attribute

ROOT = Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
SETUPTOOLS = CONFIG["tool"]["setuptools"]
SOURCES = ("cptlogs", "sim", "cli")


def _packages_in(folder: str, name: str) -> set[str]:
    return {".".join((name, *p.parent.relative_to(ROOT / folder).parts))
            for p in (ROOT / folder).rglob("__init__.py")}


def test_the_package_list_is_every_package_of_the_tree():
    mapped = {name: folder for name, folder in SETUPTOOLS["package-dir"].items()}
    assert mapped == {"cptlogs.sim": "sim", "cptlogs.cli": "cli"}
    expected = _packages_in("cptlogs", "cptlogs") | {
        p for name, folder in mapped.items() for p in _packages_in(folder, name)}
    assert sorted(SETUPTOOLS["packages"]) == sorted(expected)


def test_the_console_script_and_the_module_entry_points():
    assert callable(attribute(CONFIG["project"]["scripts"]["cptlogs"]))
    for module in ("cptlogs.sim.calibrate", "cptlogs.sim.calibrate_likelihood"):
        done = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        assert done.stdout.startswith(f"usage: python -m {module}"), done.stdout


def _run(*args, **kwargs) -> str:
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True,
                          timeout=600, **kwargs)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def _copy_sources(to: Path) -> Path:
    """The files a build reads, copied (a build writes build/ and *.egg-info beside them)."""
    to.mkdir()
    for name in ("pyproject.toml", "README.md"):
        (to / name).write_bytes((ROOT / name).read_bytes())
    files = subprocess.run(["git", "ls-files", *SOURCES], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split()
    for name in files:
        (to / name).parent.mkdir(parents=True, exist_ok=True)
        (to / name).write_bytes((ROOT / name).read_bytes())
    return to


def _dummy(folder: Path) -> Path:
    """A distribution ``dummy-sim-cli`` with top-level packages ``sim`` and ``cli``."""
    folder.mkdir()
    (folder / "pyproject.toml").write_text(
        '[build-system]\nrequires = ["setuptools"]\nbuild-backend = "setuptools.build_meta"\n'
        '[project]\nname = "dummy-sim-cli"\nversion = "1.0"\n'
        '[tool.setuptools]\npackages = ["sim", "cli"]\n')
    for package in ("sim", "cli"):
        (folder / package).mkdir()
        (folder / package / "__init__.py").write_text(f'OWNER = "dummy {package}"\n')
    return folder


def _reuse_kernel_cache(site: Path) -> None:
    """Give the installed copy the repository's numba cache: its files (``__pycache__``
    ``*.nbi``, ``*.nbc`` and cptlogs.jit.cache's stamps) and each source's modification time,
    which numba's index checks with its size.  A cache that does not fit (stale, another
    numba) is only slower: numba compiles."""
    for folder, package in (("cptlogs", "cptlogs"), ("sim", "cptlogs/sim")):
        for cached in (ROOT / folder).rglob("__pycache__/*"):
            if cached.suffix in (".nbi", ".nbc", ".sha256"):
                rel = cached.relative_to(ROOT / folder)
                (site / package / rel).parent.mkdir(parents=True, exist_ok=True)
                (site / package / rel).write_bytes(cached.read_bytes())
        for source in (ROOT / folder).rglob("*.py"):
            installed = site / package / source.relative_to(ROOT / folder)
            if installed.is_file():
                stat = source.stat()
                os.utime(installed, ns=(stat.st_atime_ns, stat.st_mtime_ns))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """cptlogs' wheel, built from the tracked sources with this interpreter's setuptools."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = _copy_sources(tmp / "src")
    name = _run(sys.executable, "-c", "import sys; from setuptools import build_meta as b; "
                "print(b.build_wheel(sys.argv[1]))", tmp, cwd=src).split()[-1]
    return tmp / name


def test_the_wheel_holds_one_top_level_package(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    tops = {n.split("/")[0] for n in names}
    assert tops == {"cptlogs", "cptlogs-0.2.0.dist-info"}
    assert {"cptlogs/sim/run.py", "cptlogs/cli/main.py", "cptlogs/profiles/moos-nav.toml",
            "cptlogs/report/replay.js"} <= set(names)
    with zipfile.ZipFile(wheel) as z:
        entry = z.read("cptlogs-0.2.0.dist-info/entry_points.txt").decode()
    assert "cptlogs = cptlogs.cli.main:main" in entry


def test_it_installs_beside_other_sim_and_cli_packages(wheel, tmp_path):
    # a fresh venv that sees this one's dependencies (a .pth line), offline: no index
    venv = tmp_path / "venv"
    _run(sys.executable, "-m", "venv", "--without-pip", venv)
    python = venv / "bin" / "python"
    site = Path(_run(python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))")
                .strip())
    (site / "deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    pip = [sys.executable, "-m", "pip", "--python", python, "install", "--quiet", "--no-index",
           "--no-deps", "--ignore-installed", "--no-build-isolation"]
    _run(*pip, _dummy(tmp_path / "dummy"))
    _run(*pip, wheel)
    _reuse_kernel_cache(site)
    owners = _run(python, "-c", "import sim, cli, cptlogs.sim, cptlogs.cli; "
                  "print(sim.OWNER, cli.OWNER, cptlogs.sim.__file__, sep='|')",
                  cwd=tmp_path).strip()  # not the repository: python -c puts the cwd first
    assert owners.split("|")[:2] == ["dummy sim", "dummy cli"]
    assert Path(owners.split("|")[2]).is_relative_to(site)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    cptlogs = venv / "bin" / "cptlogs"
    assert "Simulate missions" in _run(cptlogs, "--help", env=env, cwd=tmp_path)
    (tmp_path / "p.toml").write_text("t_max_s = 3.0\nspinup_s = 1.0\n")
    out = _run(cptlogs, "sim", "run", "--params", tmp_path / "p.toml", "-o", tmp_path / "m",
               "--export", "mcap-log", tmp_path / "m.mcap", env=env, cwd=tmp_path)
    assert out.startswith("seed 0: 3.00 s simulated"), out
    assert "valid" in _run(cptlogs, "validate", tmp_path / "m", env=env, cwd=tmp_path)
