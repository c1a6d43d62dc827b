"""The report's interactive replay in a real browser: Debian's chromium driven by Playwright
opens the duck sample's report as a file:// page, once for the whole module.

The expected values come from the replay itself (``declare``, as ``cptlogs declare --all``
reports it) and from the page's Bokeh sources, never from the page's own state alone:
what the page draws is read from the sources its plots draw.
"""

import math
import re
from pathlib import Path

import pytest

from cptlogs.dataset import Mission
from cptlogs.geo import LocalFrame
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.report.html import report_html, write_report
from cptlogs.report.replaymodel import replay_model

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
def page(duck):
    """The report open in headless chromium, with every request and console message."""
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                                     args=LAUNCH_ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 1400})
        page.requests, page.problems = [], []
        page.on("request", lambda r: page.requests.append(r.url))
        page.on("console", lambda m: page.problems.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: page.problems.append(str(e)))
        page.goto(duck[2].as_uri())
        page.wait_for_function("window.cptlogsReplay && window.cptlogsReplay.ready")
        page.evaluate("document.getElementById('cptlogs-replay').scrollIntoView()")
        yield page
        browser.close()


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
