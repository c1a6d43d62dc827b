"""``-o`` and ``--force`` through click's CliRunner: every data-loss case exits 2 with
one line and leaves every byte of the user's files as it was; so does every command
on a dataset another process is replacing."""

import hashlib
from pathlib import Path

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.export import write_csv, write_mcap
from tests.conftest import small_mission
from tests.midreplace import replacing


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def snapshot(folder: Path) -> dict[str, str]:
    """Every file and directory under ``folder`` with the sha256 of the files."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            if p.is_file() else "dir" for p in sorted(folder.rglob("*"))}


def refused(result, *words: str) -> None:
    assert result.exit_code == 2, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("cptlogs: error: "), result.stderr
    assert "Traceback" not in result.output
    for word in words:
        assert word in lines[0]


@pytest.fixture
def log(tmp_path) -> Path:
    return write_mcap(small_mission(), tmp_path / "duck.mcap")


@pytest.fixture
def mission(tmp_path, log) -> Path:
    assert run("ingest", log, "-o", tmp_path / "m").exit_code == 0
    return tmp_path / "m"


def test_ingest_force_keeps_a_users_directory(tmp_path, log):
    user = tmp_path / "user_dir"
    (user / "sub").mkdir(parents=True)
    (user / "thesis.tex").write_text("years of work")
    before = snapshot(tmp_path)
    refused(run("ingest", log, "-o", user, "--force"), "user_dir", "'sub' and 1 more")
    assert snapshot(tmp_path) == before


def test_ingest_force_keeps_a_users_file_added_to_a_mission(tmp_path, log, mission):
    (mission / "thesis.tex").write_text("years of work")
    before = snapshot(tmp_path)
    refused(run("ingest", log, "-o", mission, "--force"), "'thesis.tex'")
    assert snapshot(tmp_path) == before


def test_ingest_never_replaces_its_raw_log(tmp_path, log):
    before = snapshot(tmp_path)
    refused(run("ingest", log, "-o", log, "--force"), "duck.mcap")
    assert snapshot(tmp_path) == before


def test_ingest_never_replaces_its_csv_folder(tmp_path):
    sensors = write_csv(small_mission(), tmp_path / "sensors")
    before = snapshot(tmp_path)
    refused(run("ingest", sensors, "-o", sensors, "--force"), "sensors")
    refused(run("ingest", sensors, "-o", sensors / "m", "--force"), "lies inside")
    assert snapshot(tmp_path) == before


def test_ingest_never_replaces_a_folder_holding_its_input(tmp_path):
    trip = tmp_path / "trip"
    trip.mkdir()
    log = write_mcap(small_mission(), trip / "log.mcap")
    before = snapshot(tmp_path)
    refused(run("ingest", log, "-o", trip, "--force"), "trip")
    assert snapshot(tmp_path) == before


def test_a_plain_file_is_not_replaced_by_a_mission(tmp_path, log):
    plain = tmp_path / "notes.txt"
    plain.write_text("mine")
    before = snapshot(tmp_path)
    refused(run("ingest", log, "-o", plain, "--force"), "is a file, not a directory")
    refused(run("sim", "run", "--t-max", "5", "-o", plain, "--force"), "notes.txt")
    assert snapshot(tmp_path) == before


def test_force_replaces_what_cptlogs_wrote(tmp_path, log, mission):
    out = tmp_path / "map.png"
    assert run("ingest", log, "-o", mission, "--force", "--mission-id", "again").exit_code == 0
    assert '"mission_id": "again"' in (mission / "mission.json").read_text()
    refused(run("ingest", log, "-o", mission), "already exists", "(--force)")
    assert run("plot", "flow", mission, "-o", out, "--dpi", 20).exit_code == 0
    assert run("plot", "flow", mission, "-o", out, "--dpi", 20, "--force").exit_code == 0
    foreign = tmp_path / "photo.png"
    foreign.write_bytes(b"\x89PNG\r\n\x1a\n a user's photo")
    refused(run("plot", "flow", mission, "-o", foreign, "--force"),
            "is not a PNG figure written by cptlogs")
    assert foreign.read_bytes() == b"\x89PNG\r\n\x1a\n a user's photo"


@pytest.mark.parametrize("command", [["declare"], ["report"], ["plot", "map"]])
def test_an_existing_directory_is_no_file_output(tmp_path, mission, command):
    folder = tmp_path / "out.png" if command[0] == "plot" else tmp_path / "out"
    folder.mkdir()
    (folder / "keep.txt").write_text("x")
    before = snapshot(tmp_path)
    refused(run(*command, mission, "-o", folder, "--force"), "is a directory, not a file")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("command", [["declare"], ["report"], ["plot", "flow"]])
def test_no_output_inside_the_mission_read(tmp_path, mission, command):
    name = "x.png" if command[0] == "plot" else "x.out"
    before = snapshot(tmp_path)
    refused(run(*command, mission, "-o", mission / name, "--force"), "lies inside")
    assert snapshot(tmp_path) == before


def test_sim_outputs_may_not_overlap(tmp_path):
    out = tmp_path / "m"
    refused(run("sim", "run", "--t-max", "5", "-o", out, "--export", "mcap-log", out / "log.mcap"),
            "lies inside")
    refused(run("sim", "run", "--t-max", "5", "-o", out, "--export", "csv-log", out), "m")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("given", [".", ""])
def test_the_current_directory_is_no_output(tmp_path, log, monkeypatch, given):
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    refused(run("ingest", log, "-o", given, "--force"), "current directory")
    assert snapshot(tmp_path) == before


def test_path_edge_cases_are_one_line(tmp_path, log, mission):
    (tmp_path / "file.txt").write_text("x")
    refused(run("ingest", log, "-o", tmp_path / "file.txt" / "m"), "Not a directory")
    refused(run("ingest", log, "-o", tmp_path / ("x" * 300)), "300 bytes long")
    refused(run("declare", mission, "-o", tmp_path / ("x" * 300)), "300 bytes long")
    refused(run("ingest", log, "-o", "/sys/cptlogs-test/m"), "cannot write /sys/cptlogs-test/m")
    (tmp_path / "link").symlink_to(mission)
    refused(run("ingest", log, "-o", tmp_path / "link", "--force"), "symbolic link")
    assert (tmp_path / "link").is_symlink()


def reading_commands(mission: Path, log: Path, out: Path) -> list[list]:
    """Every command that opens the mission dataset at ``mission``, and ingest onto it."""
    return [["info", mission], ["validate", mission], ["declare", mission],
            ["sweep", mission, "--eps", "3:5:1", "-o", out / "s.parquet"],
            ["plot", "flow", mission, "-o", out / "f.png"],
            ["report", mission, "-o", out / "r.html"],
            ["export", mission, "--to", "geojson", "-o", out / "m.geojson"],
            ["ingest", log, "-o", mission, "--force"]]


@pytest.mark.parametrize("stop", [0, 1, 2])
def test_a_dataset_being_replaced_is_refused_by_every_command(tmp_path, log, mission, stop):
    out = tmp_path / "out"
    out.mkdir()
    with replacing(mission, stop):
        before = snapshot(tmp_path)
        for args in reading_commands(mission, log, out):
            refused(run(*args), f"{mission}: another cptlogs process is replacing it (pid ",
                    "try again when it ends")
        assert snapshot(tmp_path) == before
    assert run("info", mission).exit_code == 0
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
