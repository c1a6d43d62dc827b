"""Start-up: ``--help``, ``--version`` and the help of every command, group and
sub-command (found by walking the click tree, so a new command is covered) import no
heavy library, ``declare`` loads only the method it replays and no pandas (and, for a short
siz_m replay, no compiled kernel), and compiling the numba kernels is announced once on
stderr on a cold cache and never when cached."""

import os
import subprocess
import sys
from pathlib import Path

import click
import pytest

from cptlogs.cli.main import cli
from tests.conftest import small_mission

HEAVY = ("pandas", "pyarrow", "numba", "matplotlib", "scipy", "xarray", "pyproj")

PROBE = """
import sys
from cptlogs.cli.main import main
sys.argv = ["cptlogs", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
print("MODULES", " ".join(sorted(sys.modules)))
"""


def _modules(*args: str) -> set[str]:
    """Every module (full dotted names) a fresh ``cptlogs ARGS`` process imported."""
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True,
                         check=True)
    line = next(x for x in out.stdout.splitlines() if x.startswith("MODULES "))
    return set(line.split()[1:])


def _loaded(*args: str) -> set[str]:
    """The top-level packages a fresh ``cptlogs ARGS`` process imported."""
    return {m.split(".")[0] for m in _modules(*args)}


def command_paths(group: click.Group, ctx: click.Context) -> list[list[str]]:
    """The name path of every command, group and sub-command under ``group``."""
    paths = []
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        paths.append([name])
        if isinstance(command, click.Group):
            paths += [[name, *sub] for sub in command_paths(command, click.Context(command))]
    return paths


COMMAND_PATHS = command_paths(cli, click.Context(cli))


def test_the_walk_reaches_the_sub_commands():
    # the tree walk finds every top-level command and the groups' sub-commands
    assert {"ingest", "declare", "plot", "sim", "export"} <= {p[0] for p in COMMAND_PATHS}
    assert {("plot", "map"), ("plot", "plume"), ("sim", "run"),
            ("sim", "montecarlo")} <= {tuple(p) for p in COMMAND_PATHS}


@pytest.mark.parametrize("args", [["--help"], ["--version"], ["-h"],
                                  *([*path, "--help"] for path in COMMAND_PATHS)],
                         ids=" ".join)
def test_help_and_version_import_no_heavy_library(args):
    loaded = _loaded(*args)
    assert "click" in loaded  # the probe did run the command line
    assert not loaded & set(HEAVY)


def test_the_probe_sees_a_command_that_does_import_them(tmp_path):
    # the same probe on a command that needs pandas sees it (so the test above can fail)
    assert {"pandas", "numba"} <= _loaded("sweep", "no-such-mission", "-o",
                                          str(tmp_path / "out.parquet"))


def test_declare_reads_checks_and_replays_a_mission_without_pandas(tmp_path):
    # pandas costs 0.4 s: declare reads the tables as Arrow, checks them (check_mission,
    # as every reading command) and replays on arrays, building no DataFrame
    mission = str(small_mission().write(tmp_path / "m"))
    loaded = _modules("declare", mission)
    assert {"cptlogs.dataset.checks", "cptlogs.replay.siz"} <= loaded  # it did check, replay
    assert "pandas" not in {m.split(".")[0] for m in loaded}
    # listing every evaluation prints the table, which is a DataFrame (so this can fail)
    assert "pandas" in _loaded("declare", mission, "--all")


@pytest.mark.parametrize("command", ["declare", "sweep", "compare", "export"])
def test_replay_commands_draw_nothing_so_load_no_matplotlib(command, tmp_path):
    # a replay needs pandas and numba, never the figures' library (it cost 0.5 s); export
    # imports the replay only once its mission is open, so it gets a real one
    args = {"sweep": ["-o", str(tmp_path / "out.parquet")],
            "export": ["--to", "geojson", "-o", str(tmp_path / "out.geojson")]}.get(command, [])
    mission = (str(small_mission().write(tmp_path / "m")) if command == "export"
               else "no-such-mission")
    loaded = _loaded(command, mission, *args)
    assert "numba" in loaded and "matplotlib" not in loaded


OTHER_METHODS = ("cptlogs.replay.upflow_cluster", "cptlogs.replay.likelihood",
                 "cptlogs.replay.likelihood_kernel", "cptlogs.replay.online",
                 "cptlogs.replay.sweep")


def test_declare_of_a_siz_m_mission_loads_siz_m_alone(tmp_path):
    mission = str(small_mission().write(tmp_path / "m"))
    loaded = _modules("declare", mission)
    assert "cptlogs.replay.siz" in loaded  # it did replay siz_m
    assert not loaded & set(OTHER_METHODS)
    # a declare of another method loads that one (so the test above can fail); its first
    # run may find the kernels' cache stale, and refreshing it imports every kernel module
    _modules("declare", mission, "--method", "upflow_cluster")
    other = _modules("declare", mission, "--method", "upflow_cluster")
    assert "cptlogs.replay.upflow_cluster" in other and "cptlogs.replay.likelihood" not in other


def _declare(mission: str, cache: str, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    return subprocess.run([sys.executable, "-c", PROBE, "declare", mission, *args], env=env,
                          capture_output=True, text=True, check=True)


def _printed(run: subprocess.CompletedProcess) -> list[str]:
    return [line for line in run.stdout.splitlines() if not line.startswith("MODULES ")]


def test_replay_kernels_announce_compiling_once_on_a_cold_cache_only(tmp_path):
    # upflow_cluster's replay always runs compiled
    mission = str(small_mission().write(tmp_path / "m"))
    cache = str(tmp_path / "numba")
    cold = _declare(mission, cache, "--method", "upflow_cluster")
    assert cold.stderr.count("compiling replay kernels, first run only") == 1, cold.stderr
    assert cold.stdout.startswith("mission m1:")
    assert any(Path(cache).rglob("*.nbi"))  # the kernels did compile into the fresh cache
    warm = _declare(mission, cache, "--method", "upflow_cluster")
    assert "compiling" not in warm.stderr, warm.stderr
    assert _printed(warm) == _printed(cold)


def test_a_short_siz_m_declare_loads_no_compiled_kernel_and_says_nothing(tmp_path):
    # loading the first compiled kernel costs a fresh process 0.4 s (numba's target, which
    # imports scipy.linalg for its BLAS probe): a short replay runs interpreted
    # (cptlogs.jit.tiered), so a cold cache stays empty and nothing is announced
    mission = str(small_mission().write(tmp_path / "m"))
    cache = tmp_path / "numba"
    run = _declare(mission, str(cache))
    assert run.stdout.startswith("mission m1:") and "compiling" not in run.stderr
    assert not any(cache.rglob("*.nbi"))
    assert "scipy.linalg" not in run.stdout.split()
    # the compiled method does load it (so the test can fail)
    assert "scipy.linalg" in _declare(mission, str(cache), "--method",
                                      "upflow_cluster").stdout.split()


@pytest.mark.parametrize(("given", "threads"), [(None, 1), ("2", min(2, os.cpu_count()))])
def test_openblas_gets_one_thread_unless_the_user_chose(given, threads):
    # the command line asks OpenBLAS for one thread (no command does linear algebra) before
    # numpy loads it, so numpy starts no BLAS thread; a user's own setting stays (OpenBLAS
    # starts at most one thread per core)
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = given
    probe = PROBE + "import os, numpy\nprint('THREADS', len(os.listdir('/proc/self/task')))\n"
    out = subprocess.run([sys.executable, "-c", probe, "--version"], env=env, text=True,
                         capture_output=True, check=True).stdout
    assert f"THREADS {threads}" in out.splitlines()
