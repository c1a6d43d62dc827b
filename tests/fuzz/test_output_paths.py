"""Hostile ``-o`` targets: nothing but cptlogs' own output may change.

Cases whose right answer is a refusal pass ``output=None``: then any change
in the working directory fails the case, whatever the exit code.
"""

import os
from pathlib import Path

import pytest
from fuzzkit.contract import Case, check
from fuzzkit.small import write_small_mcap


def _setup(work: Path) -> Path:
    """The small log in ``trip/``, a CSV folder, a user's folder, a plain file, a symlink."""
    (work / "trip").mkdir()
    log = write_small_mcap(work / "trip" / "log.mcap", {"origin_lat": "36.0",
                                                        "origin_lon": "-75.0"})
    (work / "user_dir" / "sub").mkdir(parents=True)
    (work / "user_dir" / "thesis.tex").write_text("chapter 1")
    (work / "notes.txt").write_text("keep me")
    os.symlink(work / "user_dir", work / "link")
    (work / "sensors").mkdir()
    (work / "sensors" / "fluorometer.csv").write_text("time,value\n1700000000,0.5\n")
    return log


# name -> (-o relative to the work dir, --force, may cptlogs write there?)
TARGETS = {
    "user folder with --force": ("user_dir", True, False),
    "the input itself with --force": ("trip/log.mcap", True, False),
    "folder holding the input with --force": ("trip", True, False),
    "plain file with --force": ("notes.txt", True, False),
    "under a regular file": ("notes.txt/out", False, False),
    "300-character name": ("x" * 300, False, True),
    "dot with --force": (".", True, False),
    "empty with --force": ("", True, False),
    "symlink to a user folder with --force": ("link", True, False),
    "beside the input": ("trip/out", False, True),
    "a CSV input folder with --force": ("sensors", True, False),
    "inside a CSV input folder": ("sensors/out", False, False),
}


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_ingest_output_target(name, worker, tmp_path):
    """``ingest LOG -o TARGET``: a refusal, or a dataset exactly at a target cptlogs may own."""
    log = _setup(tmp_path)
    target, force, writable = TARGETS[name]
    source = tmp_path / "sensors" if target.startswith("sensors") else log
    args = ["ingest", source, "-o", target, *(["--force"] if force else [])]
    check(worker, Case("output paths", name, args, tmp_path,
                       output=tmp_path / target if writable else None))


def test_force_replaces_a_previous_dataset(worker, tmp_path):
    """``--force`` over a dataset cptlogs wrote replaces it and leaves nothing beside it."""
    log = _setup(tmp_path)
    assert worker.run(["ingest", log, "-o", tmp_path / "out"], tmp_path).exit_code == 0
    check(worker, Case("output paths", "previous dataset with --force",
                       ["ingest", log, "-o", tmp_path / "out", "--force"], tmp_path,
                       output=tmp_path / "out"))


@pytest.mark.parametrize("command", ["declare", "report"])
def test_dataset_command_over_a_user_folder(command, worker, tmp_path):
    """``declare``/``report -o USER_DIR --force`` must not replace a folder it did not write."""
    log = _setup(tmp_path)
    assert worker.run(["ingest", log, "-o", tmp_path / "mission"], tmp_path).exit_code == 0
    check(worker, Case("output paths", f"{command} -o user folder --force",
                       [command, tmp_path / "mission", "-o", "user_dir", "--force"], tmp_path,
                       output=None))
