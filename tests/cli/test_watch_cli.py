"""``cptlogs watch`` through the CLI: JSON lines, the end equal to ``declare``, the
dataset equal to ``ingest``'s, one-line errors, the status line on a terminal (a
pseudo-terminal) and a Ctrl-C during the end (in process, and a real SIGINT)."""

import json
import os
import pty
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from tests.conftest import CLI_MAIN, ctrl_c_default, reaped, wait_while_running

DUCK = Path(__file__).parents[2] / "data_samples" / "duck_mission.mcap"


def test_watch_of_a_finished_log_ends_when_idle_with_declare_answer(tmp_path):
    log = shutil.copy(DUCK, tmp_path / "duck.mcap")
    runner = CliRunner()
    watched = runner.invoke(cli, ["watch", str(log), "--idle", "0.1", "--json",
                                  "-o", str(tmp_path / "watched")])
    assert watched.exit_code == 0, watched.output
    events = [json.loads(line) for line in watched.output.splitlines()]
    assert [e["event"] for e in events].count("lcdp") == 7
    end = events[-1]
    assert end["event"] == "end" and end["reason"] == "no growth for 0.1 s"
    ingested = runner.invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "ingested")])
    assert ingested.exit_code == 0, ingested.output
    declared = json.loads(runner.invoke(cli, ["declare", str(tmp_path / "ingested"),
                                              "--json"]).output)
    assert {k: end[k] for k in declared} == declared
    for name in ("mission.json", "nav.parquet", "chem.parquet", "flow.parquet"):
        assert (tmp_path / "watched" / name).read_bytes() == \
            (tmp_path / "ingested" / name).read_bytes()


def test_watch_prints_declare_wording(tmp_path):
    result = CliRunner().invoke(cli, ["watch", str(DUCK), "--idle", "0.1"])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert "LCDP 7 at 178.2 s (21.0, -0.3) m" in lines
    assert ("SIZ at 183.2 s: R 1.0 m <= eps 4 m: declared (21.2, -0.1) m, "
            "36.18330 N 75.74976 W") in lines
    assert lines[-2:] == ["declared at t 183.220 s (2026-01-01T00:03:03.220000000Z) after 7 "
                          "LCDPs: x 21.19 m, y -0.10 m (lat 36.1832991, lon -75.7497645)",
                          "error to the true source: 1.19 m"]


def test_bad_input_gets_ingest_message(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\x01" * 40)
    runner = CliRunner()
    ingested = runner.invoke(cli, ["ingest", str(bad), "-o", str(tmp_path / "m")])
    watched = runner.invoke(cli, ["watch", str(bad), "--idle", "0.1"])
    assert ingested.exit_code == watched.exit_code == 2
    message = ingested.stderr.strip().splitlines()[-1]
    assert message.startswith("cptlogs: error: ") and "Traceback" not in watched.output
    assert watched.stderr.strip().splitlines()[-1] == message


def test_bad_watch_options_are_one_line_errors(tmp_path):
    runner = CliRunner()
    for args, text in ((["--idle", "0"], "(--idle)"), (["--max-lag", "nan"], "(--max-lag)"),
                       (["--eps", "-1"], "--eps"),
                       (["--method", "upflow_cluster", "--eps", "3"], "--eps")):
        result = runner.invoke(cli, ["watch", str(DUCK), *args])
        assert result.exit_code == 2, (args, result.output)
        assert result.stderr.startswith("cptlogs: error: ") and text in result.stderr, args


def test_an_existing_output_is_refused_before_watching(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    result = CliRunner().invoke(cli, ["watch", str(DUCK), "-o", str(tmp_path / "out")])
    assert result.exit_code == 2 and "cptlogs: error:" in result.stderr


def test_json_lines_with_verbose_are_one_object_per_event(tmp_path):
    result = CliRunner().invoke(cli, ["watch", str(DUCK), "--idle", "0.1", "--json", "-v"])
    assert result.exit_code == 0, result.output
    kinds = [json.loads(line)["event"] for line in result.output.splitlines()]
    assert {"hit", "behavior", "lcdp", "evaluation", "declaration"} <= set(kinds)
    assert kinds[-1] == "end" and kinds.count("declaration") == 1


PAUSED_WRITE = """
import os, sys, time
from pathlib import Path
from cptlogs.dataset import Mission

write_files = Mission.write_files


def paused(self, folder, checked=False):
    write_files(self, folder, checked)  # the whole dataset, in its temporary directory
    Path(os.environ["WATCH_READY"]).touch()
    time.sleep(600)  # until a Ctrl-C


Mission.write_files = paused
""" + CLI_MAIN


def test_the_status_line_on_a_terminal_is_cleared_before_each_event_line(tmp_path):
    """stdout and stderr on one pseudo-terminal, as in a shell: the status line is there
    and every event line starts on a cleared line."""
    log = shutil.copy(DUCK, tmp_path / "duck.mcap")
    leader, follower = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-c", CLI_MAIN, "watch", str(log), "--idle", "1"],
                            stdin=subprocess.DEVNULL, stdout=follower, stderr=follower)
    os.close(follower)
    received = []
    try:
        while True:
            try:
                data = os.read(leader, 65536)
            except OSError:  # EIO: the process closed the terminal
                break
            if not data:
                break
            received.append(data)
    finally:
        os.close(leader)
        proc.wait(timeout=120)
    assert proc.returncode == 0
    text = b"".join(received).decode().replace("\r\n", "\n")  # the terminal's line ends
    clear = "\r\x1b[K"
    segments = text.split(clear)
    statuses = [s for s in segments if s.startswith("cptlogs watch: ")]
    assert segments[0] == "" and text.endswith(clear)
    assert any(re.fullmatch(r"cptlogs watch: evaluated to \d+\.\d s, 7 evaluations", s)
               for s in statuses), statuses
    assert all("\n" not in s for s in statuses)  # cleared before any line that follows
    lines = [line for s in segments if not s.startswith("cptlogs watch: ")
             for line in s.splitlines()]
    assert "LCDP 7 at 178.2 s (21.0, -0.3) m" in lines
    assert lines[-1] == "error to the true source: 1.19 m"


@pytest.mark.parametrize("where, message", [
    ("cptlogs.dataset.mission.Mission.write_files",
     "interrupted: the finished files were not ingested; {out} was not written"),
    ("cptlogs.watch.session.declaration_at", "interrupted: wrote {out}; the end was not reported"),
])
def test_a_ctrl_c_during_the_end_stops_it_with_one_line_and_status_130(tmp_path, monkeypatch,
                                                                     where, message):
    out = tmp_path / "m"

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(where, interrupted)
    result = CliRunner().invoke(cli, ["watch", str(DUCK), "--idle", "0.1", "-o", str(out)])
    assert result.exit_code == 130, result.output
    assert result.stderr == message.format(out=out) + "\n"
    assert "LCDP 7 at 178.2 s (21.0, -0.3) m" in result.stdout.splitlines()
    assert sorted(os.listdir(tmp_path)) == ([] if "not written" in message else ["m"])


def test_a_second_ctrl_c_stops_the_final_ingest_and_writes_nothing(tmp_path):
    """A real SIGINT to end the watch, then one while the final ingest writes -o: its
    temporary directory holds the whole dataset, paused there until the signal."""
    log = shutil.copy(DUCK, tmp_path / "duck.mcap")
    out, ready = tmp_path / "m", tmp_path / "ready"
    proc = subprocess.Popen([sys.executable, "-c", PAUSED_WRITE, "watch", str(log),
                             "-o", str(out)], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=ctrl_c_default,
                            env={**os.environ, "WATCH_READY": str(ready),
                                 "PYTHONUNBUFFERED": "1"})
    with reaped(proc):
        first = proc.stdout.readline()  # an event: the watch is following the log
        assert first, proc.communicate()
        proc.send_signal(signal.SIGINT)  # the first Ctrl-C: the end begins
        wait_while_running(proc, ready.exists)
        assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".m.")]  # writing
        proc.send_signal(signal.SIGINT)  # the second, during the final ingest
        _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert stderr.splitlines()[-1] == (f"interrupted: the finished files were not ingested; "
                                       f"{out} was not written")
    assert "Traceback" not in stderr
    assert "\x1b[K" not in stderr and "cptlogs watch:" not in stderr  # stderr is no terminal
    assert sorted(os.listdir(tmp_path)) == ["duck.mcap", "ready"]  # no m, no temporary
