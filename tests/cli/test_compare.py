"""``cptlogs compare`` and ``cptlogs plot compare`` through click's CliRunner: rows equal to
``cptlogs declare`` on each mission, a Monte Carlo observe campaign's folder (rows equal
to the vehicle's online declarations), outputs, the verdict, and the error paths."""

import json
import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.dataset import Source
from cptlogs.replay.compare import read_compare
from cptlogs.replay.methods import get_method, method_names
from cptlogs.replay.siz import SizParams
from cptlogs.replay.verdict import verdict
from cptlogs.sim.montecarlo import MISSIONS, run_batch
from cptlogs.sim.params import SimParams
from tests.cptlogs.replay.conftest import EAST, HITS, NAV, TURNING, build


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def write(path, mission_id, source=(20.0, 0.0), flow=EAST):
    truth = None if source is None else Source(lat=None, lon=None, x_m=source[0], y_m=source[1])
    build(HITS, NAV, flow, source=truth).with_meta(mission_id=mission_id).write(path)
    return path


@pytest.fixture
def two(tmp_path):
    return (write(tmp_path / "a", "a"), write(tmp_path / "b", "b", (21.0, 2.0), TURNING))


def test_rows_equal_declare_on_each_mission(two):
    res = run("compare", *two, "--method", "siz_m", "--method", "siz_m:eps_m=3,n_dec=2",
              "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert [m["label"] for m in doc["methods"]] == ["siz_m eps_m=4.0 n_dec=3",
                                                    "siz_m eps_m=3.0 n_dec=2"]
    rows = iter(doc["rows"])
    for path in two:
        for options in ((), ("--eps", 3, "--n-dec", 2)):
            declared = json.loads(run("declare", path, "--json", *options).stdout)
            row = next(rows)
            assert row["mission"] == declared["mission"] and row["method"] == "siz_m"
            for key in ("declared", "t_s", "x_m", "y_m", "lat", "lon", "error_m"):
                assert row[key] == declared[key], key
    assert doc["missions"] == 2 and doc["skipped"] == []


def test_table_output_and_parquet(two, tmp_path):
    out = tmp_path / "c.parquet"
    res = run("compare", *two, "--method", "siz_m", "-o", out)
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("2 missions x 1 method\n| Table II | siz_m |\n")
    assert "| Success rate | 1 of 2 (50.00 %) |" in res.stdout
    assert res.stdout.endswith(f"wrote {out}\n")
    assert read_compare(out)["mission"].tolist() == ["a", "b"]
    again = run("compare", *two, "--method", "siz_m", "-o", out)
    assert again.exit_code == 2 and "already exists" in again.stderr and "(--force)" in again.stderr
    assert run("compare", *two, "--method", "siz_m", "-o", out, "--force").exit_code == 0
    figure = tmp_path / "c.png"
    res = run("plot", "compare", out, "-o", figure)
    assert res.exit_code == 0, res.output
    assert figure.stat().st_size > 10_000
    html = tmp_path / "r.html"
    res = run("report", two[0], "--compare", out, "-o", html)
    assert res.exit_code == 0, res.output
    text = html.read_text()
    assert f"<h2>Declarers compared: <code>{out}</code></h2>" in text
    assert '<img alt="declarers: error CDF, identification times, outcomes"' in text
    assert "<tr><th>Table II</th><th>siz_m</th></tr><tr><td>Success rate</td><td>1 of 2" in text
    assert "STD n/a</td>" in text and "n/a m" not in text and "n/a s" not in text


def test_a_mission_without_source_is_skipped_and_said(two, tmp_path):
    unknown = write(tmp_path / "u", "u", source=None)
    res = run("compare", *two, unknown, "--method", "siz_m")
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("2 missions x 1 method; 1 mission without a known source "
                                 "skipped\n")
    assert "cptlogs: warning: mission 'u'" in res.stderr and "no known source" in res.stderr
    doc = json.loads(run("compare", *two, unknown, "--json").stdout)
    assert doc["skipped"] == ["u"]
    rows, html = tmp_path / "c.parquet", tmp_path / "r.html"
    assert run("compare", *two, unknown, "--method", "siz_m", "-o", rows).exit_code == 0
    assert run("report", two[0], "--compare", rows, "-o", html).exit_code == 0
    assert "1 mission without a known source skipped." in html.read_text()


def test_an_observe_campaign_folder_gives_the_online_declarations(tmp_path):
    params = SimParams(t_max_s=150.0, spinup_s=40.0, start_x_m=45.0, start_y_m=-10.0)
    # what a campaign's worker does: simulate, keep the missions in RESULTS/missions/
    online = run_batch(params, [3, 7], True, str(tmp_path / "mc" / MISSIONS)).to_pandas()
    out = tmp_path / "c.parquet"
    res = run("compare", tmp_path / "mc", "-o", out, "--method", "siz_m")
    assert res.exit_code == 0, res.output
    rows = read_compare(out)
    assert rows["declared"].tolist() == [False, True]  # seed 3 finds no source in 150 s
    assert rows["mission"].tolist() == [f"mc-seed-{s:06d}" for s in online["seed"]]
    assert rows["outcome"].tolist() == online["outcome"].replace("overtime", "none").tolist()
    for row, run_ in zip(rows.itertuples(), online.itertuples(), strict=True):
        if row.declared:
            assert (row.t_s, row.x_m, row.y_m) == pytest.approx(
                (run_.decl_t_s, run_.decl_x_m, run_.decl_y_m), abs=1e-6)
            assert row.error_m == pytest.approx(run_.error_m)
        # first approach from the nav fixes (measured) rather than the true state
        assert math.isnan(row.ident_time_s) == math.isnan(run_.ident_time_s)


@pytest.mark.parametrize(("args", "message"), [
    (("nowhere",), "nowhere: no such mission or folder"),
    (("a", "--method", "nosuch"), "unknown declaration method 'nosuch'"),
    (("a", "--method", "siz_m:eps_m=-1"), "eps_m must be a positive"),
    (("a", "a"), "the mission is given twice"),
    (("a", "-o", "a/c.parquet"), "which this command also reads or writes"),
])
def test_errors_are_one_line_and_status_2(two, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    res = run("compare", *args)
    assert res.exit_code == 2, res.output
    assert message in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_every_declarer_by_default(two):
    doc = json.loads(run("compare", two[0], "--json").stdout)
    assert [m["method"] for m in doc["methods"]] == list(method_names())
    assert doc["methods"][0]["params"] == get_method("siz_m").params_json(SizParams())


def test_a_bad_method_text_is_a_usage_error(two):
    res = run("compare", two[0], "--method", "siz_m:eps_m")
    assert res.exit_code == 2 and "expected NAME or NAME:KEY=VALUE" in res.stderr


def test_plot_compare_refuses_other_files(tmp_path):
    pd.DataFrame({"x": [1]}).to_parquet(tmp_path / "x.parquet")
    res = run("plot", "compare", tmp_path / "x.parquet", "-o", tmp_path / "x.png")
    assert res.exit_code == 2 and "not a cptlogs compare output" in res.stderr


def test_the_verdict_of_each_method_against_the_first(two, tmp_path):
    out = tmp_path / "c.parquet"
    args = ("compare", *two, "--method", "siz_m", "--method", "siz_m:eps_m=3,n_dec=2",
            "--method", "upflow_cluster")
    res = run(*args, "-o", out, "--seed", 5)
    assert res.exit_code == 0, res.output
    expected = [verdict(read_compare(out), label, "siz_m eps_m=4.0 n_dec=3",
                        np.random.default_rng(5))
                for label in ("siz_m eps_m=3.0 n_dec=2", "upflow_cluster")]
    assert "\nVerdict against siz_m eps_m=4.0 n_dec=3 (bootstrap seed 5):\n" in res.stdout
    for v in expected:
        assert "\n".join(v.lines()) in res.stdout
    doc = json.loads(run(*args, "--json", "--seed", 5).stdout)
    assert doc["seed"] == 5 and doc["verdicts"] == [v.to_json() for v in expected]
    assert doc["verdicts"][0]["n_missions"] == 2 and doc["verdicts"][0]["resamples"] == 10_000
    default = json.loads(run(*args, "--json").stdout)
    assert default["seed"] == 0


def test_two_missions_are_too_few_for_a_bootstrap_interval(two):
    res = run("compare", *two, "--method", "siz_m", "--method", "siz_m:eps_m=3,n_dec=2")
    assert res.exit_code == 0, res.output
    # eps 3 m, n_dec 2 is valid with a time on both missions, the defaults on one
    assert "ratio 0.618 (no bootstrap 95% interval: 2 against 1 missions with an " \
        "identification time, it needs 5 each)\n" in res.stdout
    assert "resamples" not in res.stdout
    doc = json.loads(run("compare", *two, "--method", "siz_m", "--method",
                         "siz_m:eps_m=3,n_dec=2", "--json").stdout)
    (v,) = doc["verdicts"]
    assert (v["candidate_timed"], v["baseline_timed"]) == (2, 1)
    assert v["ident_ratio_low"] is None and v["ident_ratio_high"] is None


def test_one_method_has_no_verdict_and_a_negative_seed_is_refused(two):
    res = run("compare", *two, "--method", "siz_m")
    assert res.exit_code == 0 and "Verdict" not in res.stdout
    assert "verdicts" not in json.loads(run("compare", *two, "--method", "siz_m",
                                            "--json").stdout)
    res = run("compare", *two, "--seed", -1)
    assert res.exit_code == 2 and "--seed" in res.stderr


def test_rows_of_an_earlier_output_print_the_same(two, tmp_path):
    out = tmp_path / "c.parquet"
    replayed = run("compare", *two, "--method", "siz_m", "--method", "upflow_cluster",
                   "-o", out, "--seed", 2)
    assert replayed.exit_code == 0, replayed.output
    again = run("compare", "--rows", out, "--seed", 2)
    assert again.exit_code == 0, again.output
    assert again.stdout == replayed.stdout.removesuffix(f"wrote {out}\n")
    assert "\nVerdict against siz_m (bootstrap seed 2):\n" in again.stdout
    doc = json.loads(run("compare", "--rows", out, "--json").stdout)
    assert doc["verdicts"][0]["candidate"] == "upflow_cluster" and doc["seed"] == 0


@pytest.mark.parametrize(("args", "message"), [
    ((), "give one or more MISSIONs (or --rows FILE)"),
    (("--rows", "c.parquet", "a"), "give no MISSION, --method, --output or --force"),
    (("--rows", "c.parquet", "--method", "siz_m"), "give no MISSION"),
    (("--rows", "a/mission.json"), "a/mission.json: cannot read Parquet"),
    (("--rows", "nosuch.parquet"), "nosuch.parquet"),
])
def test_rows_errors(two, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    res = run("compare", *args)
    assert res.exit_code == 2, res.output
    assert message in res.stderr


def test_a_bad_method_parameter_hints_method_not_a_flag_that_does_not_exist(two):
    res = run("compare", *two, "--method", "siz_m:eps_m=-1")
    assert res.exit_code == 2
    assert res.stderr == ("cptlogs: error: eps_m must be a positive number of metres, got -1.0 "
                          "(--method)\n")
