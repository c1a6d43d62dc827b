"""The report's interactive replay in a real browser: Debian's chromium driven by Playwright
opens reports as file:// pages (one browser for the module): the duck sample's, a mission
merged from a PD0 file, a simulated mission replayed with ``likelihood`` (its posterior
layer), the duck sample with three declarers (their layers) and the report ``cptlogs
watch --html`` rewrites while the duck sample is written.

The expected values come from the replay itself (``declare``, as ``cptlogs declare --all``
reports it) and from the page's Bokeh sources, never from the page's own state alone:
what the page draws is read from the sources its plots draw.
"""

import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.dataset import Mission
from cptlogs.export import write_csv, write_mcap
from cptlogs.geo import LocalFrame
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.replay.likelihood import replay_state, with_track_bounds
from cptlogs.replay.method import Streams
from cptlogs.report.html import report_html, write_report
from cptlogs.report.replaymodel import replay_model
from cptlogs.sim.mission import write_mission
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run

CHROMIUM = Path("/usr/bin/chromium")
SAMPLE = Path(__file__).parents[3] / "data_samples" / "duck_mission.mcap"
LAUNCH_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--no-first-run"]

pytest.importorskip("bokeh", reason="the replay needs bokeh: pip install 'cptlogs[report]'")
sync_api = pytest.importorskip("playwright.sync_api",
                               reason="the browser tests need playwright (the test extra)")
pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason=f"browser tests did not run: {CHROMIUM} is missing (apt-get install chromium)")

DRAWN = """() => {
  const doc = Bokeh.documents[0], get = (n) => doc.get_model_by_name(n).data;
  const s = window.cptlogsReplay;
  return {t: s.t, state_lcdps: s.lcdps, n: Array.from(get("lcdps").n).map(Number),
          box_x: Array.from(get("box").x), box_y: Array.from(get("box").y),
          declared: Array.from(get("declared").x).length, evaluation: s.evaluation};
}"""


@pytest.fixture(scope="module")
def duck(tmp_path_factory):
    """The ingested duck sample, its replay and its report file."""
    tmp = tmp_path_factory.mktemp("replay")
    ingest([SAMPLE], tmp / "duck")
    mission = Mission.open(tmp / "duck")
    result = declare(mission)
    path = write_report(report_html(mission, result, dpi=30), tmp / "duck.html")
    return mission, result, path


@pytest.fixture(scope="module")
def browser():
    """Headless chromium, one for the module."""
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                                     args=LAUNCH_ARGS)
        yield browser
        browser.close()


def open_report(browser, path: Path):
    """The report at ``path`` open in ``browser``, with every request and console error."""
    page = browser.new_page(viewport={"width": 1200, "height": 1400})
    page.requests, page.problems = [], []
    page.on("request", lambda r: page.requests.append(r.url))
    page.on("console", lambda m: page.problems.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.problems.append(str(e)))
    page.goto(path.as_uri())
    page.wait_for_function("window.cptlogsReplay && window.cptlogsReplay.ready")
    page.evaluate("document.getElementById('cptlogs-replay').scrollIntoView()")
    return page


@pytest.fixture(scope="module")
def page(duck, browser):
    """The duck sample's report open in headless chromium."""
    page = open_report(browser, duck[2])
    yield page
    page.close()


def slide(page, t: float) -> dict:
    """Move the page's slider to ``t`` as a user's input does, and read what is drawn."""
    page.evaluate("""(t) => { const s = document.getElementById("replay-slider");
                             s.value = String(t); s.dispatchEvent(new Event("input")); }""", t)
    return page.evaluate(DRAWN)


def test_the_page_fetches_nothing_and_logs_no_error(duck, page):
    slide(page, 100.0)
    assert page.requests == [duck[2].as_uri()]
    assert page.problems == []


def test_at_each_time_the_lcdps_box_and_declared_source_are_the_replays(duck, page):
    _, result, _ = duck
    every = result.to_json(evaluations=True)["evaluations"]  # cptlogs declare --all --json
    t_last = result.lcdps["t_last_s"].tolist()
    # Times a range input holds exactly (it keeps up to about 15 significant digits).
    times = [0.0, *t_last, *(round(t - 0.01, 6) for t in t_last),
             *(e["t_eval"] for e in every), round(result.t_s - 1e-3, 6), result.t_s, 200.0]
    for t in times:
        drawn = slide(page, t)
        assert drawn["t"] == t
        formed = [i for i, tl in enumerate(t_last) if tl <= t]
        assert drawn["state_lcdps"] == formed and drawn["n"] == [i + 1 for i in formed], t
        last = [k for k, e in enumerate(every) if e["t_eval"] <= t]
        box = every[last[-1]] if last else None
        if box is None or box.get("box_x0_m") is None:
            assert drawn["box_x"] == [], t
        else:
            assert drawn["box_x"] == [box[f"box_x{i}_m"] for i in range(4)], t
            assert drawn["box_y"] == [box[f"box_y{i}_m"] for i in range(4)], t
        assert drawn["declared"] == (1 if t >= result.t_s else 0), t


def test_the_arrow_keys_step_through_the_events_in_order(duck, page):
    mission, result, _ = duck
    events = replay_model(mission, result).events["t_s"].tolist()
    slide(page, 0.0)
    page.locator("#replay-slider").focus()
    visited = []
    for _ in events:
        page.keyboard.press("ArrowRight")
        visited.append(page.evaluate("window.cptlogsReplay.t"))
    assert visited == events
    assert set(result.lcdps["t_last_s"]) | set(result.lcdps["t_eval_s"]) <= set(visited)
    assert result.t_s in visited
    page.keyboard.press("ArrowLeft")
    assert page.evaluate("window.cptlogsReplay.t") == events[-2]


def tooltip(page, x_m: float, y_m: float, plot: str = "map") -> str:
    xy = page.evaluate(f"window.cptlogsReplay.screenXY({x_m}, {y_m}, {plot!r})")
    page.mouse.move(0, 0)
    page.mouse.move(*xy)
    content = page.locator(".bk-tooltip-content:visible").first
    content.wait_for(state="visible")
    return content.inner_text()


def test_hovering_an_lcdp_shows_its_documented_fields(duck, page):
    mission, result, _ = duck
    slide(page, result.t_s)
    row = result.lcdps.iloc[3]
    text = tooltip(page, row["x_m"], row["y_m"])
    assert "LCDP:\t4" in text and f"T_last:\t{row['t_last_s']:.2f} s" in text
    assert f"flow toward:\t{row['f_dir_deg']:.1f} deg" in text
    rank = list(replay_model(mission, result).evaluations["held"].iloc[-1]).index(3) + 1
    assert f"up-flow rank:\t{rank} of 6" in text
    assert "in the box:\t" + ("yes" if 3 in result.lcdps["box_members"].iloc[-1] else "no") \
        in text
    cursor = page.evaluate("document.getElementById('replay-cursor').textContent")
    lat, lon, x, y = map(float, re.fullmatch(
        r"cursor lat (\S+), lon (\S+) \(x (\S+) m, y (\S+) m\)", cursor).groups())
    assert math.hypot(x - row["x_m"], y - row["y_m"]) < 0.2  # the pixel under the mouse
    origin = mission.meta.origin
    want = [float(v) for v in LocalFrame(origin.lat, origin.lon).to_latlon(x, y)]
    assert (lat, lon) == pytest.approx(want, abs=2e-7)  # printed to 1e-7 deg


def test_hovering_an_evaluation_shows_r_and_the_decision(duck, page):
    _, result, _ = duck
    k = int(result.lcdps["declared"].to_numpy().argmax())
    row = result.lcdps.iloc[k]
    text = tooltip(page, row["t_eval_s"], row["r_m"], "r")
    assert f"R:\t{row['r_m']:.2f} m" in text and "decision:\tdeclares" in text


def test_clicking_or_dragging_on_a_time_series_moves_the_slider(page):
    slide(page, 0.0)
    xy = page.evaluate("window.cptlogsReplay.screenXY(100.0, 0.5, 'chem')")
    page.mouse.click(*xy)
    t = page.evaluate("window.cptlogsReplay.t")
    assert t == pytest.approx(100.0, abs=1.0)
    assert float(page.locator("#replay-slider").input_value()) == pytest.approx(t, abs=1e-9)
    start, end = (page.evaluate(f"window.cptlogsReplay.screenXY({t}, 10, 'r')")
                  for t in (50.0, 150.0))
    page.mouse.move(*start)
    page.mouse.down()
    page.mouse.move(*end, steps=5)
    page.mouse.up()
    assert page.evaluate("window.cptlogsReplay.t") == pytest.approx(150.0, abs=1.0)


# A PD0-merged mission: vehicle nav in MCAP, current from a real PD0 file, fluorometer CSV.

WINRIVER = Path(__file__).parents[2] / "data" / "adcp" / "winriver01.PD0"  # see its README.md
WINRIVER_START_NS = 1_491_394_184_640_000_000  # its first ensemble, UTC (tests/cli)


@pytest.fixture(scope="module")
def pd0(tmp_path_factory):
    """The mission of tests/cli/test_mixed_inputs.py, its replay and its report."""
    tmp = tmp_path_factory.mktemp("pd0")
    t = np.arange(0.0, 330.0, 0.1)
    time = pd.Series(pd.to_datetime(WINRIVER_START_NS + (t * 1e9).astype(np.int64), utc=True))
    x, y = 40.0 - 0.1 * t + 3.0 * np.sin(t / 5.0), 3.0 * np.cos(t / 5.0)
    hits = (np.abs(y) < 1.0) & ((t % 37.0) < 25.0)
    write_mcap(Mission.build("nav", nav=pd.DataFrame({"time": time, "x_m": x, "y_m": y})),
               tmp / "vehicle.mcap")
    write_csv(Mission.build("chem", chem=pd.DataFrame(
        {"time": time, "value": np.where(hits, 1.0, 0.05)})), tmp / "fluoro")
    ingest([tmp / "vehicle.mcap", WINRIVER, tmp / "fluoro"], tmp / "m", origin="44.92,-66.99")
    mission = Mission.open(tmp / "m")
    assert [p.format for p in mission.meta.provenance] == ["mcap", "pd0", "csv"]
    result = declare(mission)
    return mission, result, write_report(report_html(mission, result, dpi=30), tmp / "m.html")


def test_a_pd0_merged_mission_replays_its_lcdps_and_the_adcp_flow(pd0, browser):
    mission, result, path = pd0
    page = open_report(browser, path)
    t_last = result.lcdps["t_last_s"].tolist()
    assert len(t_last) > 3
    flow_t = mission.t_s("flow")
    east, north = (mission.flow[c].to_numpy(float) for c in ("east_mps", "north_mps"))
    for t in [5.0, *t_last, *(round(t - 0.01, 6) for t in t_last), 300.0]:
        drawn = slide(page, t)
        assert drawn["n"] == [i + 1 for i, tl in enumerate(t_last) if tl <= t], t
        k = np.searchsorted(flow_t, t, side="right") - 1  # the last ensemble at or before t
        text = page.evaluate("document.getElementById('replay-flow').textContent")
        if k < 0:
            assert text == "", t
            continue
        toward = np.degrees(np.arctan2(east[k], north[k])) % 360  # by hand: east, north
        speed, direction = map(float, re.fullmatch(r"flow (\S+) m/s toward (\S+) deg",
                                                   text).groups())
        # printed to 0.01 m/s and 1 deg, from the page's values to 1e-3 (docs/report.md)
        assert abs(speed - np.hypot(east[k], north[k])) <= 0.005 + 1e-3, t
        assert abs((direction - toward + 180) % 360 - 180) <= 0.5 + 1e-3, t
    assert page.requests == [path.as_uri()] and page.problems == []
    page.close()


# A simulated mission replayed with the likelihood declarer: its posterior layer.

@pytest.fixture(scope="module")
def likelihood(tmp_path_factory):
    """A simulated mission (seed 2, 300 s, never stopping on a declaration) and its
    likelihood replay's report."""
    tmp = tmp_path_factory.mktemp("likelihood")
    write_mission(run(replace(SimParams(), t_max_s=300.0), 2, observe=True), tmp / "sim")
    mission = Mission.open(tmp / "sim")
    result = declare(mission, "likelihood")
    assert result.declared
    path = write_report(report_html(mission, result, dpi=30), tmp / "lk.html")
    return mission, result, path


@pytest.fixture(scope="module")
def lk_page(likelihood, browser):
    page = open_report(browser, likelihood[2])
    yield page
    page.close()


POSTERIOR = """() => {
  const s = Bokeh.documents[0].get_model_by_name("posterior-0").data;
  if (!s.image.length) return null;
  const img = s.image[0];
  return {v: Array.from(img, (v) => (isNaN(v) ? null : v)), h: img.shape[0], w: img.shape[1],
          x: s.x[0], y: s.y[0], dw: s.dw[0], dh: s.dh[0],
          status: document.getElementById("replay-status").textContent};
}"""


def drawn_posterior(page, t: float) -> dict | None:
    """The posterior map drawn at ``t``: log10(p / p_max) per cell, rows from the south."""
    slide(page, t)
    drawn = page.evaluate(POSTERIOR)
    if drawn is not None:
        drawn["v"] = np.array([np.nan if v is None else v for v in drawn["v"]]).reshape(
            drawn["h"], drawn["w"])
    return drawn


STEP = 6.0 / 254  # decades per level (docs/report.md)


def test_the_posterior_layer_is_each_evaluations_map(likelihood, lk_page):
    _, result, _ = likelihood
    table = result.evaluations
    assert drawn_posterior(lk_page, table["t_eval_s"].iloc[0] - 0.01) is None
    maps = set()
    for k, row in enumerate(table.itertuples()):
        drawn = drawn_posterior(lk_page, row.t_eval_s)
        assert f"posterior of evaluation {k + 1} ({row.t_eval_s:.2f} s)" in drawn["status"]
        cell = drawn["dw"] / drawn["w"]
        assert cell == result.params.cell_m  # every map of this mission at full resolution
        # The cell holding the evaluation's mode is at the map's maximum.
        i = int((row.mode_x_m - drawn["x"]) // cell)
        j = int((row.mode_y_m - drawn["y"]) // cell)
        assert drawn["v"][j, i] == 0.0, k
        # The mass within radius_m of the mode, from the cells drawn, is the evaluation's.
        p = np.nan_to_num(10.0 ** drawn["v"])
        cx = drawn["x"] + (np.arange(drawn["w"]) + 0.5) * cell
        cy = drawn["y"] + (np.arange(drawn["h"]) + 0.5) * cell
        disc = np.hypot(*np.meshgrid(cx - row.mode_x_m, cy - row.mode_y_m)) <= \
            result.params.radius_m
        assert p[disc].sum() / p.sum() == pytest.approx(row.mass, rel=10 ** STEP - 1), k
        assert lk_page.evaluate("window.cptlogsReplay.snapshots[0]") == k
        if k + 1 < len(table):  # the map stays until the next evaluation
            later = drawn_posterior(lk_page, round(table["t_eval_s"].iloc[k + 1] - 0.01, 6))
            assert lk_page.evaluate("window.cptlogsReplay.snapshots[0]") == k
            assert np.array_equal(np.nan_to_num(later["v"], nan=9),
                                  np.nan_to_num(drawn["v"], nan=9)), k
        maps.add((drawn["x"], drawn["y"], np.nan_to_num(drawn["v"], nan=9).tobytes()))
    assert len(maps) > len(table) / 2  # the map the slider shows changes as the mission goes


def test_the_last_posterior_drawn_is_the_replays_own_map(likelihood, lk_page):
    mission, result, _ = likelihood
    streams = Streams.of(mission, result.threshold)
    params = with_track_bounds(result.params, streams.x_m, streams.y_m)
    log_map = replay_state(streams, params).grid  # the map after the whole replay
    v = (log_map - log_map.max()) / math.log(10)  # log10(p / p_max), by hand
    drawn = drawn_posterior(lk_page, result.evaluations["t_eval_s"].iloc[-1])
    i0 = round((drawn["x"] - params.x_min_m) / params.cell_m)
    j0 = round((drawn["y"] - params.y_min_m) / params.cell_m)
    want = v[i0:i0 + drawn["w"], j0:j0 + drawn["h"]].T  # rows along y, as drawn
    assert (v >= -6).sum() == (want >= -6).sum()  # the crop holds every cell drawn
    shown = want >= -6
    assert np.array_equal(np.isfinite(drawn["v"]), shown)
    assert np.abs(drawn["v"][shown] - want[shown]).max() <= STEP / 2 + 1e-9
    assert lk_page.requests == [likelihood[2].as_uri()] and lk_page.problems == []


# Three declarers on the duck sample, through the command line.

THREE = ("siz_m", "likelihood", "upflow_cluster:k=2")


@pytest.fixture(scope="module")
def three(duck, browser, tmp_path_factory):
    """The duck sample's report with three declarers, what ``declare --json`` and
    ``compare --json`` report for each, and the page."""
    mission = duck[0]
    path = tmp_path_factory.mktemp("three") / "three.html"
    runner = CliRunner()
    made = runner.invoke(cli, ["report", str(mission.path), "-o", str(path),
                               *(a for m in THREE for a in ("--method", m))])
    assert made.exit_code == 0, made.output
    declared = []
    for spec in THREE:
        name, _, params = spec.partition(":")
        args = ["declare", str(mission.path), "--method", name, "--json", "--all",
                *(a for p in filter(None, [params]) for a in ("--param", p))]
        out = runner.invoke(cli, args)
        assert out.exit_code == 0, out.output
        declared.append(json.loads(out.stdout))
    compared = runner.invoke(cli, ["compare", str(mission.path), "--json",
                                   *(a for m in THREE for a in ("--method", m))])
    assert compared.exit_code == 0, compared.output
    rows = json.loads(compared.stdout)["rows"]
    for doc, row in zip(declared, rows, strict=True):
        assert (row["t_s"], row["x_m"], row["y_m"]) == (doc["t_s"], doc["x_m"], doc["y_m"])
    page = open_report(browser, path)
    yield declared, page, path
    page.close()


LAYER_STATE = """() => {
  const doc = Bokeh.documents[0];
  return Array.from(document.querySelectorAll("#replay-layers input"), (box) => ({
    checked: box.checked, label: box.parentElement.textContent,
    visible: JSON.parse(box.dataset.names).map((n) => doc.get_model_by_name(n).visible)}));
}"""


def declared_points(page) -> list[list[float]]:
    """The declared source drawn of each declarer (the primary's, then the others')."""
    return page.evaluate("""() => {
      const get = (n) => Bokeh.documents[0].get_model_by_name(n).data;
      return ["declared", "d1-declared", "d2-declared"].map(
        (n) => Array.from(get(n).x).concat(Array.from(get(n).y)));
    }""")


def test_each_declarers_source_appears_at_its_own_declaration_time(three):
    declared, page, path = three
    times = [doc["t_s"] for doc in declared]
    assert len(set(times)) == 3  # three different moments
    for k, doc in enumerate(declared):
        slide(page, round(doc["t_s"] - 1e-3, 6))
        before = declared_points(page)
        slide(page, doc["t_s"])
        after = declared_points(page)
        for j, other in enumerate(declared):
            shown = [other["x_m"], other["y_m"]]
            assert before[j] == (shown if other["t_s"] < doc["t_s"] else []), (k, j)
            assert after[j] == (shown if other["t_s"] <= doc["t_s"] else []), (k, j)
    labels = [state["label"] for state in page.evaluate(LAYER_STATE)]
    assert [label.split(":")[0].strip(" \u25a0\n") for label in labels] == \
        ["siz_m", "likelihood", "upflow_cluster k=2"]
    assert page.requests == [path.as_uri()] and page.problems == []


def test_each_declarers_layer_toggles_alone(three):
    _, page, _ = three
    slide(page, 200.0)
    boxes = page.locator("#replay-layers input")
    assert all(all(s["visible"]) for s in page.evaluate(LAYER_STATE))
    for k in range(3):
        boxes.nth(k).click()
        state = page.evaluate(LAYER_STATE)
        for j, s in enumerate(state):
            assert s["checked"] == (j != k)
            assert s["visible"] == [j != k] * len(s["visible"]), (k, j)
        boxes.nth(k).click()
        assert all(all(s["visible"]) for s in page.evaluate(LAYER_STATE))
    assert page.problems == []


# The report ``cptlogs watch --html`` rewrites while the log grows.

def test_the_report_watch_rewrites_opens_and_shows_the_declaration(duck, browser, tmp_path):
    from cptlogs.watch.htmlview import HtmlView
    from cptlogs.watch.session import Watch
    from tests.cptlogs.watch.chunks import sources, write_in_chunks
    from tests.cptlogs.watch.test_session import FakeClock

    _, result, _ = duck
    log, path = tmp_path / "duck.mcap", tmp_path / "live.html"
    versions = []

    def step():
        watch.step()
        versions.append(path.read_bytes() if path.exists() else None)

    with Watch([log], lambda event: None, sinks=[HtmlView(path, every_s=1.0, dpi=30)],
               clock=FakeClock()) as watch:
        write_in_chunks(sources(SAMPLE, log), np.random.default_rng(13), 3, step)
    assert len({v for v in versions if v is not None}) >= 2  # rewritten as the log grew
    page = open_report(browser, path)
    assert page.inner_text("h1") == "cptlogs report: mission duck-sample"
    slide(page, result.t_s)
    declared = page.evaluate("""() => {
      const d = Bokeh.documents[0].get_model_by_name("declared").data;
      return Array.from(d.x).concat(Array.from(d.y)); }""")
    assert declared == [result.x_m, result.y_m]
    assert page.requests == [path.as_uri()] and page.problems == []
    page.close()
