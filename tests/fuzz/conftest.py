"""Fixtures of the fuzz suite: the CLI worker, baseline ingests of the samples, the summary."""

import shutil
from pathlib import Path

import pytest
from fuzzkit import profile, summary
from fuzzkit.runner import Worker

profile.register()


@pytest.fixture(scope="session")
def worker():
    """The process that runs every fuzz command (restarted after a crash)."""
    w = Worker()
    yield w
    w.stop()


@pytest.fixture(scope="session")
def baseline(worker, tmp_path_factory):
    """Ingest an intact input once; returns its dataset directory (a function of the input)."""
    done: dict[Path, Path] = {}

    def ingest(source: Path) -> Path:
        if source not in done:
            work = tmp_path_factory.mktemp("baseline")
            copy = work / source.name
            (shutil.copytree if source.is_dir() else shutil.copy)(source, copy)
            outcome = worker.run(["ingest", copy, "-o", work / "out"], work)
            assert outcome.exit_code == 0, f"baseline ingest of {source} failed: {outcome}"
            done[source] = work / "out"
        return done[source]

    return ingest


def pytest_terminal_summary(terminalreporter):
    """Print the fuzz tally: cases per target, passed, failed, and the failing cases."""
    if summary.TALLIES:
        terminalreporter.section(f"fuzz summary ({profile.current().name} profile)")
        for line in summary.lines():
            terminalreporter.write_line(line)
