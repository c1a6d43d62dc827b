"""The replay's data model: the replay's own LCDPs and evaluations, every one, against the
hand-worked mission of conftest.py; what is decimated stays within its tolerance."""

import importlib
import itertools
import json
import logging
import re

import numpy as np
import pytest

from cptlogs import imports
from cptlogs.dataset import Mission
from cptlogs.errors import MissingExtraError
from cptlogs.replay.declare import declare
from cptlogs.report import replayview
from cptlogs.report.html import report_html
from cptlogs.report.replaymodel import (
    CHEM_BINS,
    TRACK_TOLERANCE_M,
    chem_envelope,
    replay_model,
)
from cptlogs.report.simplify import simplify


def test_the_model_holds_every_lcdp_and_evaluation_as_worked_by_hand(fig_mission):
    mission = fig_mission()
    model = replay_model(mission, declare(mission))
    assert model.lcdps["t_last_s"].tolist() == [4.0, 11.0, 20.0, 33.0, 45.0]
    assert model.lcdps["n"].tolist() == [1, 2, 3, 4, 5]
    assert model.lcdps["utc"].iloc[0] == "2026-01-01T00:00:04.000000000Z"
    assert model.lcdps[["x_m", "y_m"]].to_numpy().tolist() == \
        [[30, 0], [20, 1], [21, -1], [19.5, 0.5], [40, 0]]
    e = model.evaluations
    assert e["t_eval_s"].tolist() == [9.0, 16.0, 25.0, 38.0, 50.0]
    assert e["declared"].tolist() == [False, False, False, True, True]
    first = e.iloc[3]
    assert first["r_m"] == pytest.approx(2.5)
    box = np.array(first["box"])
    assert box[:, 0].min() == pytest.approx(19.5) and box[:, 0].max() == pytest.approx(21)
    assert box[:, 1].min() == pytest.approx(-1) and box[:, 1].max() == pytest.approx(1)
    # In the east flow the most up-flow LCDP is the westmost: x 19.5, 20, 21, then 30.
    assert first["held"] == [3, 1, 2, 0] and first["members"] == [3, 1, 2]
    assert e["held"].iloc[0] == [0]  # too few LCDPs: held in time order, no box
    assert e["box"].iloc[0] is None and np.isnan(e["r_m"].iloc[0])
    assert model.meta["declared"]["t_s"] == 38.0
    assert model.meta["source"] == {"x_m": 20.0, "y_m": 0.0}


def test_the_held_order_begins_with_the_box_members_of_every_evaluation(fig_mission):
    mission = fig_mission(flow=(0.6, -0.8))
    result = declare(mission)
    model = replay_model(mission, result)
    for held, members in zip(model.evaluations["held"], result.lcdps["box_members"],
                             strict=True):
        assert tuple(held[:len(members)]) == tuple(members)


def test_events_are_the_hit_runs_lcdps_evaluations_mode_changes_and_declaration(fig_mission):
    mission = fig_mission()
    model = replay_model(mission, declare(mission))
    kinds = dict(zip(model.events["t_s"], model.events["kinds"], strict=True))
    runs = [t for t, k in kinds.items() if "hit run" in k]
    assert runs == [2.0, 10.0, 20.0, 30.0, 33.0, 45.0]  # hits at most 1 s apart: one run
    assert [t for t, k in kinds.items() if "LCDP" in k] == [4.0, 11.0, 20.0, 33.0, 45.0]
    assert [t for t, k in kinds.items() if "behaviour" in k] == [4.0, 12.0, 40.0, 50.0]
    assert kinds[38.0] == "evaluation, declaration"
    assert kinds[20.0] == "hit run, LCDP"
    assert list(model.events["t_s"]) == sorted(set(model.events["t_s"]))


def test_a_run_of_one_hit_is_a_one_millimetre_stroke_and_longer_runs_follow_the_track(
        fig_mission):
    mission = fig_mission()
    hits = replay_model(mission, declare(mission)).hits
    runs = np.split(np.c_[hits.t_s, hits.x_m, hits.y_m],
                    np.flatnonzero(np.isnan(hits.x_m)) + 1)[:-1]
    by_start = {run[0, 0]: run[:-1] for run in runs}
    assert by_start[20.0].tolist() == [[20.0, 21.0, -1.0], [20.0, 21.001, -1.0]]
    assert by_start[2.0].tolist() == [[2.0, 40.0, 0.0], [4.0, 30.0, 0.0]]  # 3 s: a line


def test_the_json_document_is_strict_json_and_keeps_the_evaluations_exact(fig_mission):
    mission = fig_mission()
    result = declare(mission)
    doc = json.loads(json.dumps(replay_model(mission, result).to_json(), allow_nan=False))
    corners = [[result.lcdps[f"box_{c}{i}_m"].iloc[3] for c in "xy"] for i in range(4)]
    assert doc["evaluations"]["box"][3] == corners
    assert doc["evaluations"]["r_m"][0] is None
    assert doc["track"]["track"]["x"][-1] is None  # each run ends in a break


def test_simplify_keeps_every_dropped_point_within_the_tolerance_of_the_line():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 40, 4000)
    x, y = 10 * np.cos(t / 7) + t, 10 * np.sin(t / 3)
    x, y = x + rng.normal(0, 0.01, len(t)), y + rng.normal(0, 0.01, len(t))
    keep = simplify(x, y, TRACK_TOLERANCE_M)
    assert keep[0] and keep[-1] and keep.sum() < len(t) / 4
    kept = np.flatnonzero(keep)
    for a, b in itertools.pairwise(kept):
        px, py = x[a + 1:b], y[a + 1:b]
        dx, dy = x[b] - x[a], y[b] - y[a]
        u = np.clip(((px - x[a]) * dx + (py - y[a]) * dy) / (dx * dx + dy * dy), 0, 1)
        assert np.all(np.hypot(px - x[a] - u * dx, py - y[a] - u * dy) <= TRACK_TOLERANCE_M)


def test_simplify_keeps_the_turn_of_a_track_that_doubles_back():
    x = np.array([0.0, 5.0, 10.0, 5.0, 2.0])
    keep = simplify(x, np.zeros(5), 0.05)
    assert keep.tolist() == [True, False, True, False, True]


def test_the_fluorometer_envelope_keeps_every_excursion(fig_mission):
    mission = fig_mission()
    n = 10 * CHEM_BINS
    value = np.zeros(n)
    value[[5, 7001, n - 1]] = [3.0, 2.0, 9.0]
    t = mission.meta.t0_ns + np.arange(n) * 10_000_000
    chem = mission.chem.iloc[:0].reindex(range(n))
    chem["time"], chem["value"] = t.astype("datetime64[ns]"), value
    many = Mission.build("many", nav=mission.nav, chem=chem, flow=mission.flow)
    env = chem_envelope(many)
    assert len(env) == 2 * CHEM_BINS
    assert sorted(env["value"].nlargest(3)) == [2.0, 3.0, 9.0]


def without_bokeh(monkeypatch) -> None:
    """Make the lazy import of Bokeh (``cptlogs.imports.optional_module``) fail as it does
    when ``cptlogs[report]`` is not installed."""
    real = importlib.import_module

    def import_module(name, *args):
        if name.partition(".")[0] == "bokeh":
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real(name, *args)

    monkeypatch.setattr(imports.importlib, "import_module", import_module)


def test_without_bokeh_the_report_is_static_and_one_line_says_how(fig_mission, monkeypatch,
                                                                   caplog):
    without_bokeh(monkeypatch)
    with pytest.raises(MissingExtraError, match=r"pip install 'cptlogs\[report\]'"):
        replayview.bokeh_version()
    mission = fig_mission()
    with caplog.at_level(logging.INFO, logger="cptlogs"):
        text = report_html(mission, declare(mission), dpi=30)
    assert "pip install 'cptlogs[report]'" in caplog.text
    assert "cptlogs-replay" not in text and "<script" not in text
    assert text.count("<img ") == 3  # map, flow, LCDPs: the static report whole
    notes = re.findall(r'<p class="note">([^<]*)</p>', text)
    assert [n for n in notes if "replay" in n] == [
        "No interactive replay: the report&#x27;s interactive replay needs the optional "
        "package &#x27;bokeh&#x27;: install it with: pip install &#x27;cptlogs[report]&#x27;"]


def test_a_mission_without_behaviour_source_or_declaration_gets_its_section(fig_mission):
    mission = fig_mission("a</script><!--b", streams=("nav", "flow", "chem"), source=False,
                          hits=[2, 3])
    result = declare(mission)
    assert not result.declared
    model = replay_model(mission, result)
    assert list(model.track) == ["track"] and model.modes.empty
    assert model.meta["declared"] is None and model.meta["source"] is None
    text = replayview.replay_html(model)
    embedded = re.search(r'id="cptlogs-replay-model">(.*?)</script>', text, re.S).group(1)
    assert json.loads(embedded)["meta"]["mission"] == "a</script><!--b"  # "<" escaped
