"""Recoverable replace (cptlogs.files.atomic): a writer killed between the renames, recovery,
stray temporaries and what ``validate`` reports."""

import contextlib
import fcntl
import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cptlogs.dataset import Mission
from cptlogs.dataset.mission import MISSION_OUTPUT
from cptlogs.dataset.validate import validate
from cptlogs.errors import OutputError, ReplaceInProgressError
from cptlogs.files import atomic, journal, writerlock
from cptlogs.files.atomic import atomic_dir, leftovers, recover
from cptlogs.files.journal import hold, journal_path
from tests.conftest import small_mission
from tests.midreplace import WRITING, kill_mid_replace, replacing

IN_PROGRESS = (r"m: another cptlogs process is replacing it \(pid \d+, started 20\d\d-.*\); "
               "try again when it ends")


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


def state(pid: int) -> str:
    """The process state letter of ``pid`` (``Z``: a zombie, exited but not reaped)."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]


@pytest.mark.parametrize("reaped", [False, True])
def test_a_killed_writer_is_gone_while_a_zombie_and_after(tmp_path, caplog, reaped):
    target = tmp_path / "m"
    small_mission().write(target)
    with replacing(target, 1) as child:
        child.kill()
        os.waitid(os.P_PID, child.pid, os.WEXITED | os.WNOWAIT)  # it has exited, unreaped
        if reaped:
            child.wait()
        else:
            assert state(child.pid) == "Z"
            os.kill(child.pid, 0)  # its PID is still taken: a PID check thinks it alive
        with caplog.at_level(logging.WARNING, logger="cptlogs"):
            mission = Mission.open(target)
        assert mission.meta.mission_id == "new"
        assert "finished the interrupted replace" in caplog.text
        assert hidden(tmp_path) == [] and validate(target) == []


def listing(folder: Path) -> list[str]:
    return sorted(str(p) for p in folder.rglob("*"))


@pytest.mark.parametrize(("stop", "kept"), [(0, "m1"), (1, "new"), (2, "new")])
def test_a_replace_in_progress_is_refused_and_left_alone(tmp_path, stop, kept):
    target = tmp_path / "m"
    small_mission().write(target)
    with replacing(target, stop):
        before = listing(tmp_path)
        with pytest.raises(ReplaceInProgressError, match=IN_PROGRESS):
            Mission.open(target)
        with pytest.raises(ReplaceInProgressError, match=IN_PROGRESS):
            validate(target)
        with pytest.raises(ReplaceInProgressError, match=IN_PROGRESS):
            small_mission().with_meta(mission_id="second").write(target, force=True)
        assert listing(tmp_path) == before
    assert Mission.open(target).meta.mission_id == kept and hidden(tmp_path) == []


def test_a_replace_begun_during_a_write_makes_that_write_leave_nothing(tmp_path):
    target = tmp_path / "m"
    small_mission().write(target)
    with contextlib.ExitStack() as child:
        with (pytest.raises(ReplaceInProgressError, match=IN_PROGRESS),
              atomic_dir(target, MISSION_OUTPUT, force=True) as tmp):
            small_mission().with_meta(mission_id="second").write_files(tmp)
            child.enter_context(replacing(target, 1))
            theirs = [name for name in hidden(tmp_path) if name != tmp.name]
        assert hidden(tmp_path) == theirs and len(theirs) == 3  # its .old, .tmp and journal
    assert Mission.open(target).meta.mission_id == "new"


def test_a_second_journal_is_refused_and_the_first_kept(tmp_path):
    target = tmp_path / "m"
    small_mission().write(target)
    with replacing(target, 0):
        text = journal_path(target).read_text()
        with (pytest.raises(ReplaceInProgressError, match=IN_PROGRESS),
              hold(target, tmp_path / ".m.1.abcd1234.tmp", tmp_path / ".m.1.abcd1234.old")):
            pass
        assert journal_path(target).read_text() == text


def test_the_lock_holds_against_the_writers_own_process(tmp_path):
    target = tmp_path / "m"
    small_mission().write(target)
    with hold(target, tmp_path / ".m.1.abcd1234.tmp", tmp_path / ".m.1.abcd1234.old"):
        with pytest.raises(ReplaceInProgressError, match=IN_PROGRESS):
            recover(target)  # as another thread would: a lockf lock would not stop it
        assert journal_path(target).exists()
    assert not journal_path(target).exists()


@pytest.mark.parametrize("pid", [os.getpid(), os.getppid()], ids=["own", "parent"])
@pytest.mark.parametrize("started", [{}, {"started": "2026-01-01T00:00:00+00:00"}],
                         ids=["older-version", "lock-free"])
def test_a_journal_whose_pid_is_taken_by_a_live_process_is_resumed(tmp_path, caplog, pid,
                                                                     started):
    target = tmp_path / "m"
    small_mission().write(target)
    new, old = tmp_path / f".m.{pid}.abcd1234.tmp", tmp_path / f".m.{pid}.abcd1234.old"
    small_mission().with_meta(mission_id="new").write(new)
    os.rename(target, old)  # what a writer killed between the renames left, lock released
    journal_path(target).write_text(json.dumps({"pid": pid, "new": new.name,
                                                "old": old.name, **started}))
    with caplog.at_level(logging.WARNING, logger="cptlogs"):
        assert Mission.open(target).meta.mission_id == "new"
    assert "finished the interrupted replace" in caplog.text and hidden(tmp_path) == []


def test_an_empty_journal_is_removed_and_nothing_moved(tmp_path, caplog):
    target = tmp_path / "m"
    small_mission().write(target)
    journal_path(target).write_text("")  # its writer was killed before it wrote a byte
    with caplog.at_level(logging.WARNING, logger="cptlogs"):
        assert Mission.open(target).meta.mission_id == "m1"
    assert "removed the empty" in caplog.text and hidden(tmp_path) == []


def test_stray_temporaries_are_removed_unless_their_writer_holds_them(tmp_path, caplog):
    target = tmp_path / "m"
    small_mission().write(target)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (tmp_path / f".m.{dead}.abcd1234.tmp").mkdir()
    (tmp_path / ".m.abcd1234.tmp").write_text("x")          # an older cptlogs' name
    (tmp_path / f".m.{os.getppid()}.abcd1234.tmp").mkdir()  # a PID alive, but no lock
    held = tmp_path / f".m.{dead}.held1234.tmp"              # a writer's lock, whatever PID
    held.mkdir()
    (tmp_path / ".m.user-notes.tmp").write_text("keep")    # not our naming
    (tmp_path / f".mm.{dead}.abcd1234.tmp").mkdir()          # another target's
    lock = os.open(held, os.O_RDONLY)
    try:
        fcntl.flock(lock, fcntl.LOCK_EX)  # as a writer's other thread: another open
        with caplog.at_level(logging.WARNING, logger="cptlogs"):
            recover(target)
        assert leftovers(target) == [f"{held}: the temporary output of a write of {target} "
                                     "still running"]
    finally:
        os.close(lock)
    assert caplog.text.count("left by an interrupted write of") == 3
    assert hidden(tmp_path) == [held.name, ".m.user-notes.tmp", f".mm.{dead}.abcd1234.tmp"]
    assert leftovers(target) == [f"{held}: the temporary output of a write of {target} "
                                 "that was interrupted"]


@pytest.mark.parametrize("reaped", [False, True])
def test_a_writer_killed_while_writing_leaves_a_temporary_the_next_command_removes(
        tmp_path, caplog, reaped):
    target = tmp_path / "m"
    small_mission().write(target)
    with replacing(target, WRITING) as child:
        tmp, = hidden(tmp_path)
        assert Mission.open(target).meta.mission_id == "m1"  # no replace yet: readable
        assert hidden(tmp_path) == [tmp]                      # and its temporary kept
        child.kill()
        os.waitid(os.P_PID, child.pid, os.WEXITED | os.WNOWAIT)
        if reaped:
            child.wait()
        with caplog.at_level(logging.WARNING, logger="cptlogs"):
            assert Mission.open(target).meta.mission_id == "m1"
        assert f"removed {tmp_path / tmp}, left by an interrupted write" in caplog.text
        assert hidden(tmp_path) == []


@pytest.mark.parametrize(("doc", "said"), [
    ({"pid": 7, "started": "2026-12-24T16:57:56+00:00"},
     " (pid 7, started 2026-12-24T16:57:56+00:00)"),
    ({"pid": 7, "started": "2026\nrm -rf"}, ""),
    ({"pid": True, "started": "2026-12-24T16:57:56+00:00"}, ""),
    ([7], ""),
])
def test_a_held_journal_is_described_only_by_what_reads(tmp_path, doc, said):
    target = tmp_path / "m"
    small_mission().write(target)
    journal_path(target).write_text(json.dumps(doc))
    lock = os.open(journal_path(target), os.O_RDONLY)
    try:
        fcntl.flock(lock, fcntl.LOCK_EX)
        with pytest.raises(ReplaceInProgressError) as err:
            recover(target)
    finally:
        os.close(lock)
    assert str(err.value) == (f"{target}: another cptlogs process is replacing it{said}; "
                              "try again when it ends")


def recover_first(monkeypatch, module, target: Path) -> list[Path]:
    """Make a recover of ``target`` run in the instant between the creation of the first of
    ``module``'s new locked files and its lock; the path it ran for."""
    raced = []

    def racing(fd, path):
        if not raced:
            raced.append(path)
            recover(target)
        return writerlock.lock_new(fd, path)
    monkeypatch.setattr(module, "lock_new", racing)
    return raced


def test_a_journal_a_reader_removed_before_its_lock_is_made_again(tmp_path, caplog,
                                                                  monkeypatch):
    target = tmp_path / "m"
    small_mission().write(target)
    raced = recover_first(monkeypatch, journal, target)
    new, old = tmp_path / ".m.1.abcd1234.tmp", tmp_path / ".m.1.abcd1234.old"
    with caplog.at_level(logging.WARNING, logger="cptlogs"), hold(target, new, old):
        assert json.loads(journal_path(target).read_text())["new"] == new.name
        with pytest.raises(ReplaceInProgressError, match=IN_PROGRESS):
            recover(target)
    assert raced == [journal_path(target)] and "removed the empty" in caplog.text
    assert hidden(tmp_path) == []


def test_a_temporary_a_reader_removed_before_its_lock_is_made_again(tmp_path, caplog,
                                                                    monkeypatch):
    target = tmp_path / "m"
    raced = recover_first(monkeypatch, atomic, target)
    with (caplog.at_level(logging.WARNING, logger="cptlogs"),
          atomic_dir(target, MISSION_OUTPUT) as tmp):
        assert raced[0] != tmp and not raced[0].exists()
        assert leftovers(target) == [f"{tmp}: the temporary output of a write of {target} "
                                     "still running"]
    assert f"removed {raced[0]}" in caplog.text
    assert target.exists() and hidden(tmp_path) == []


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
