"""Recoverable replace (cptlogs.files.atomic): a writer killed between the renames, recovery,
stray temporaries and what ``validate`` reports."""

import json
import logging
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from cptlogs.dataset import Mission
from cptlogs.dataset.validate import validate
from cptlogs.errors import OutputError
from cptlogs.files.atomic import journal_path, leftovers, recover
from tests.conftest import small_mission

ROOT = Path(__file__).resolve().parents[3]
# The child replaces the mission at argv[1] by one with id "new", stopping (and writing
# the marker argv[2]) right after rename number argv[3]: 1 = target moved to .old,
# 2 = the new one moved into place, 0 = before the first rename (journal written).
CHILD = textwrap.dedent("""
    import os, sys, time
    target, marker, stop = sys.argv[1], sys.argv[2], int(sys.argv[3])
    from cptlogs.dataset import Mission
    real, calls = os.rename, []

    def rename(src, dst):
        if stop == 0:
            open(marker, "w").close()
            time.sleep(600)
        real(src, dst)
        calls.append(dst)
        if len(calls) == stop:
            open(marker, "w").close()
            time.sleep(600)

    mission = Mission.open(target).with_meta(mission_id="new")
    os.rename = rename
    mission.write(target, force=True)
""")


def kill_mid_replace(target: Path, stop: int) -> None:
    """Run the child until it reaches ``stop``, then SIGKILL it."""
    marker = target.parent / "reached"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(target), str(marker), str(stop)],
                             cwd=ROOT, stderr=subprocess.PIPE)
    give_up = time.monotonic() + 120  # a hung child fails the test instead of hanging it
    try:
        while not marker.exists():
            if child.poll() is not None:
                raise AssertionError(f"child ended early: {child.stderr.read().decode()}")
            if time.monotonic() > give_up:
                raise AssertionError("child never reached the replace")
            time.sleep(0.02)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
        child.stderr.close()
    marker.unlink()


def hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.mark.parametrize(("stop", "kept", "action"), [
    (0, "m1", "rolled back the interrupted replace"),
    (1, "new", "finished the interrupted replace"),   # no dataset at the target on old code
    (2, "new", "finished the interrupted replace"),
])
def test_a_writer_killed_mid_replace_is_finished_or_rolled_back(tmp_path, caplog, stop, kept,
                                                                action):
    target = tmp_path / "m"
    small_mission().write(target)
    kill_mid_replace(target, stop)
    assert journal_path(target).exists()
    assert (stop == 1) != target.exists()
    with caplog.at_level(logging.WARNING, logger="cptlogs"):
        mission = Mission.open(target)
    assert mission.meta.mission_id == kept
    assert action in caplog.text
    assert hidden(tmp_path) == [] and validate(target) == []


def test_the_next_write_recovers_too(tmp_path, caplog):
    target = tmp_path / "m"
    small_mission().write(target)
    kill_mid_replace(target, 1)
    with caplog.at_level(logging.WARNING, logger="cptlogs"):
        small_mission().with_meta(mission_id="third").write(target, force=True)
    assert "finished the interrupted replace" in caplog.text
    assert Mission.open(target).meta.mission_id == "third" and hidden(tmp_path) == []


def test_stray_temporaries_of_dead_writers_are_removed_and_others_kept(tmp_path, caplog):
    target = tmp_path / "m"
    small_mission().write(target)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (tmp_path / f".m.{dead}.abcd1234.tmp").mkdir()
    (tmp_path / ".m.abcd1234.tmp").write_text("x")          # an older cptlogs' name
    (tmp_path / f".m.{os.getppid()}.abcd1234.tmp").mkdir()  # a live writer's
    (tmp_path / ".m.user-notes.tmp").write_text("keep")    # not our naming
    (tmp_path / f".mm.{dead}.abcd1234.tmp").mkdir()          # another target's
    with caplog.at_level(logging.WARNING, logger="cptlogs"):
        recover(target)
    assert caplog.text.count("left by an interrupted write of") == 2
    assert hidden(tmp_path) == [f".m.{os.getppid()}.abcd1234.tmp", ".m.user-notes.tmp",
                                f".mm.{dead}.abcd1234.tmp"]
    assert leftovers(target) == [f"{tmp_path}/.m.{os.getppid()}.abcd1234.tmp: the temporary "
                                 f"output of a write of {target} still running"]


def test_validate_reports_what_an_interrupted_write_left(tmp_path):
    target = tmp_path / "m"
    small_mission().write(target)
    (tmp_path / ".m.a1b2c3d4.old").mkdir()  # what older versions left beside the target
    problems = validate(target)
    assert problems == [f"{tmp_path}/.m.a1b2c3d4.old: a previous {target} kept by an "
                        "interrupted replace; delete it if the current one is right"]


def test_an_old_copy_left_by_older_versions_is_restored_when_the_target_is_gone(tmp_path,
                                                                               caplog):
    small_mission().write(tmp_path / "m")
    os.rename(tmp_path / "m", tmp_path / ".m.a1b2c3d4.old")
    with caplog.at_level(logging.WARNING, logger="cptlogs"):
        assert validate(tmp_path / "m") == []
    assert "restored" in caplog.text and hidden(tmp_path) == []


def test_a_damaged_journal_is_an_error_naming_it(tmp_path):
    target = tmp_path / "m"
    small_mission().write(target)
    journal_path(target).write_text("{not json")
    with pytest.raises(OutputError, match=r"\.m\.cptlogs-replace\.json, left by an interrupted "
                                          r"replace of .*m, cannot be read"):
        Mission.open(target)


def test_a_journal_naming_other_files_touches_nothing(tmp_path):
    target = tmp_path / "m"
    small_mission().write(target)
    (tmp_path / "precious").write_text("keep")
    journal_path(target).write_text(json.dumps({"pid": 1 << 30, "new": "precious",
                                                "old": "precious"}))
    with pytest.raises(OutputError, match=r"names files that are not .*m's temporary siblings"):
        recover(target)
    assert (tmp_path / "precious").read_text() == "keep"
