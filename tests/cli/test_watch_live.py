"""``cptlogs watch`` in a process of its own following an alog that another process
writes at 20 times the mission's pace, in pieces cut anywhere with random pauses
(``tests/cptlogs/watch/livewriter.py``, seeded): its JSON lines equal ``declare`` on the
finished file and ``-o`` equals ``ingest``'s; Ctrl-C (SIGINT) in the middle of the
writing leaves a valid dataset equal to ``ingest`` of what the file held then."""

import json
import os
import queue
import signal
import subprocess
import sys
import threading
from pathlib import Path
from types import SimpleNamespace

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.ingest import ingest
from tests.conftest import CLI_MAIN, ctrl_c_default
from tests.cptlogs.watch.cases import (
    SIM_OPTIONS,
    SIM_ORIGIN,
    assert_declare_equal,
    assert_same_dataset,
    simulated_log,
)

ROOT = Path(__file__).resolve().parents[2]
SEED = 21
"""A mission of 268 s that declares after 10 LCDPs: 13.4 s at 20 times its pace."""
SPEED = 20.0
WAIT_S = 120.0
"""How long a line is waited for before the test gives up (a hung process)."""
WATCH = ["--profile", "moos-nav", "--origin", SIM_ORIGIN, "--json"]
IDLE = "6"
"""The watch's ``--idle``: far longer than any pause of the writer (exponential, 0.34 s on
average) or its start."""
QUIET_S = 2.0
"""Ctrl-C is sent once the watch has printed nothing for this long (it polls, and
reports nothing new): a Ctrl-C while it reports is tested in-process
(tests/cptlogs/watch/test_ctrl_c_while_reporting.py)."""
PART = 0.55
"""The share of the alog the interrupted writer has to write: its fourth LCDP is
evaluated at 85.5 s of the 268 s."""


@pytest.fixture(scope="module")
def mission(tmp_path_factory):
    """The simulated mission's alog and how long it lasts (s)."""
    log, vehicle = simulated_log(tmp_path_factory.mktemp("sim"), SEED, "alog", 400.0)
    return log, float(vehicle.t_s[-1])


class Lines:
    """The lines a process prints, read as they come by a thread of their own."""

    def __init__(self, stream) -> None:
        self.queue: queue.Queue = queue.Queue()
        self.thread = threading.Thread(target=self._pump, args=(stream,), daemon=True)
        self.thread.start()

    def _pump(self, stream) -> None:
        for line in stream:
            self.queue.put(line)
        self.queue.put(None)

    def next(self) -> dict | None:
        """The next event, or None at the end of the output."""
        line = self.queue.get(timeout=WAIT_S)
        return None if line is None else json.loads(line)

    def until_quiet(self, seconds: float) -> list[dict]:
        """The events printed until none comes for ``seconds``."""
        events = []
        while True:
            try:
                line = self.queue.get(timeout=seconds)
            except queue.Empty:
                return events
            if line is None:
                self.queue.put(None)
                return events
            events.append(json.loads(line))

    def rest(self) -> list[dict]:
        events = []
        while (event := self.next()) is not None:
            events.append(event)
        return events


def start_watch(log: Path, output: Path, *args: str) -> tuple[subprocess.Popen, Lines]:
    proc = subprocess.Popen([sys.executable, "-c", CLI_MAIN, "watch", str(log), *WATCH, *args,
                             "-o", str(output)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            preexec_fn=ctrl_c_default)
    return proc, Lines(proc.stdout)


def start_writer(source: Path, target: Path, seconds: float) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "tests.cptlogs.watch.livewriter",
                             str(source), str(target), str(seconds), "--chunks", "40",
                             "--seed", str(SEED)], cwd=ROOT)


def begun(source: Path, target: Path) -> None:
    """The alog's header and the start of its first line, the rest still to come: the
    watch says what it waits for before the writer starts."""
    data = source.read_bytes()
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(data[:data.index(b"\n%%%%") + 90])


def as_reported(docs: list[dict]) -> list[SimpleNamespace]:
    """The events as ``declare``'s are compared (``kind``, ``doc``), revisions applied."""
    reported = []
    for doc in docs:
        kind = doc.pop("event")
        if kind == "revised":
            del reported[len(reported) - doc["events"]:]
        elif kind in ("lcdp", "evaluation", "declaration"):
            reported.append(SimpleNamespace(kind=kind, doc=doc))
    return reported


def finish(proc: subprocess.Popen, lines: Lines) -> list[dict]:
    events = lines.rest()
    proc.wait(timeout=WAIT_S)
    assert proc.returncode == 0, proc.stderr.read()
    return events


def stop(*procs: subprocess.Popen) -> None:
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_watch_follows_an_alog_written_in_real_time(mission, tmp_path):
    source, duration_s = mission
    live, out = tmp_path / "live" / source.name, tmp_path / "watched"
    begun(source, live)
    proc, lines = start_watch(live, out, "--idle", IDLE)
    writer = None
    try:
        first = lines.next()
        assert first is not None and first["event"] == "waiting", first
        writer = start_writer(source, live, duration_s / SPEED)
        writer.wait(timeout=WAIT_S)
        assert writer.returncode == 0
        events = finish(proc, lines)
    finally:
        stop(proc, *([writer] if writer else []))
    assert live.read_bytes() == source.read_bytes()
    assert not any(e["event"] == "revised" for e in events)  # an alog: nothing to revise
    end = events[-1]
    assert end["event"] == "end" and end["reason"] == f"no growth for {IDLE} s"
    reference = ingest(live, tmp_path / "ingested", **SIM_OPTIONS["alog"].kwargs())
    assert_same_dataset(out, tmp_path / "ingested")
    result = assert_declare_equal(as_reported(events[:-1]), reference.mission)
    assert {k: end[k] for k in result.to_json()} == result.to_json()


def test_ctrl_c_in_the_middle_leaves_the_dataset_of_what_was_written(mission, tmp_path):
    whole, duration_s = mission
    data = whole.read_bytes()
    source = tmp_path / whole.name  # where the writer stops at the latest, inside a line
    source.write_bytes(data[:round(PART * len(data))])
    live, out = tmp_path / "live" / source.name, tmp_path / "watched"
    begun(source, live)
    proc, lines = start_watch(live, out)
    writer = None
    try:
        assert lines.next()["event"] == "waiting"
        writer = start_writer(source, live, PART * duration_s / SPEED)
        events = []
        while sum(e["event"] == "lcdp" for e in events) < 4:  # the writer is mid-way
            event = lines.next()
            assert event is not None, proc.stderr.read()
            events.append(event)
        writer.send_signal(signal.SIGSTOP)  # the file stays as it is, maybe mid-line
        events += lines.until_quiet(QUIET_S)  # between polls: not while reporting
        os.kill(proc.pid, signal.SIGINT)
        events += finish(proc, lines)
    finally:
        stop(proc, *([writer] if writer else []))
    assert len(live.read_bytes()) < len(data)
    end = events[-1]
    assert end["event"] == "end" and end["reason"] == "interrupted"
    validated = CliRunner().invoke(cli, ["validate", str(out)])
    assert validated.exit_code == 0, validated.output
    reference = ingest(live, tmp_path / "ingested", **SIM_OPTIONS["alog"].kwargs())
    assert_same_dataset(out, tmp_path / "ingested")
    assert_declare_equal(as_reported(events[:-1]), reference.mission, must_declare=False)
