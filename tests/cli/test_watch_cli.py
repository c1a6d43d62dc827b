"""``cptlogs watch`` through the CLI: JSON lines, the end equal to ``declare``, the
dataset equal to ``ingest``'s, one-line errors."""

import json
import shutil
from pathlib import Path

from click.testing import CliRunner

from cptlogs.cli.main import cli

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
