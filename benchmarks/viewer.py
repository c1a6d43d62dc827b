"""Report replay size and speed: the HTML report of the duck sample and of the 2-hour
mission of ``benchmarks/report.py``, each with SIZ_M alone and with the three declarers
(``siz_m``, ``likelihood`` with its posterior layer, ``upflow_cluster``), opened in
headless chromium (targets: at most 2 MB for the duck sample and 10 MB for the 2-hour
mission, interactive within 3 s, a slider redraw in at most 50 ms).

Prints, for each: the file size and the part of it the replay adds, the time to write
the report, the time to interactive (``performance.now()`` in the page when the replay
is ready, i.e. since navigation started), and the slider redraw at 30 seeded times:
the page's own update of the plots' sources (``cptlogsReplay.lastRedrawMs``) and the
time until the next frame is painted (``requestAnimationFrame``, so at least one frame
interval), median and maximum; and, as a baseline for the machine's load, the time a page
of one empty Bokeh plot takes to render.  ``--screenshot PATH`` also writes the duck sample's
replay at its declaration time, zoomed on the SIZ box, as a PNG (``docs/img/replay.png``).
Run: ``.venv/bin/python benchmarks/viewer.py`` (needs ``/usr/bin/chromium``).
"""

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
from playwright.sync_api import sync_playwright
from report import synthetic_mission  # benchmarks/report.py
from resultrow import print_row

from cptlogs.dataset import Mission
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.report.html import report_html, write_report
from cptlogs.report.replaymodel import replay_model
from cptlogs.report.replayview import replay_html

CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--no-first-run"]
SAMPLE = Path(__file__).parents[1] / "data_samples" / "duck_mission.mcap"
REDRAWS = 30
THREE = ("siz_m", "likelihood", "upflow_cluster")
MEASURE = """async (times) => {
  const R = window.cptlogsReplay, sync = [], frame = [];
  for (const t of times) {
    const began = performance.now();
    R.setTime(t);
    sync.push(R.lastRedrawMs);
    await new Promise((done) => requestAnimationFrame(() => done()));
    frame.push(performance.now() - began);
  }
  return {sync: sync, frame: frame};
}"""


def measure(browser, path: Path, name: str, screenshot: Path | None = None) -> str:
    """Print the page's figures; returns them in brief for the results row."""
    page = browser.new_page(viewport={"width": 1200, "height": 1400})
    requests = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto(path.as_uri())
    page.wait_for_function("window.cptlogsReplay && window.cptlogsReplay.ready",
                           timeout=120_000)
    ready_ms = page.evaluate("window.cptlogsReplay.readyMs")
    meta = page.evaluate("JSON.parse(document.getElementById('cptlogs-replay-model')"
                         ".textContent).meta")
    rng = np.random.default_rng(11)
    times = rng.uniform(meta["t_start_s"], meta["t_end_s"], REDRAWS).tolist()
    out = page.evaluate(MEASURE, times)
    sync, frame = np.array(out["sync"]), np.array(out["frame"])
    print(f"{name}: time to interactive {ready_ms / 1000:.2f} s (target 3 s); redraw "
          f"{np.median(sync):.0f} ms median, {sync.max():.0f} ms max; to the next frame "
          f"{np.median(frame):.0f} ms median, {frame.max():.0f} ms max (target 50 ms); "
          f"{len(requests)} request(s)")
    if screenshot is not None:
        if meta["declared"] is not None:
            page.evaluate(f"window.cptlogsReplay.setTime({meta['declared']['t_s']!r})")
            page.click("#replay-zoom")
        page.wait_for_timeout(500)
        page.locator("#cptlogs-replay").screenshot(path=str(screenshot))
        print(f"wrote {screenshot}")
    page.close()
    return (f"interactive {ready_ms / 1000:.1f} s, redraw {np.median(sync):.0f} ms median "
            f"({sync.max():.0f} max), next frame {np.median(frame):.0f} ms median")


def baseline(browser, out: Path) -> str:
    """The same for a page of one empty Bokeh plot (Bokeh's own ``file_html``, its library
    inlined): what the machine's load does to any Bokeh page, beside the replay's."""
    from bokeh.embed import file_html
    from bokeh.plotting import figure
    from bokeh.resources import INLINE

    path = out / "empty.html"
    path.write_text(file_html(figure(width=300, height=200), INLINE, "empty"),
                    encoding="utf-8")
    page = browser.new_page()
    page.goto(path.as_uri())
    page.wait_for_function("window.Bokeh && Bokeh.documents.length > 0 && "
                           "Bokeh.documents[0].is_idle", timeout=120_000)
    took = page.evaluate("performance.now()") / 1000
    print(f"one empty Bokeh plot (baseline): interactive after {took:.2f} s")
    page.close()
    return f"{took:.1f} s"


def write(mission: Mission, out: Path, name: str, methods: tuple[str, ...] = ("siz_m",)
          ) -> tuple[Path, str]:
    """Write the report of ``methods`` replayed over ``mission``; its path and size."""
    start = time.perf_counter()
    result, *others = (declare(mission, m) for m in methods)
    path = write_report(report_html(mission, result, others=others), out / f"{name}.html",
                        force=True)
    took = time.perf_counter() - start
    replay = len(replay_html(replay_model(mission, result, others)).encode())
    print(f"{name}: {path.stat().st_size / 1e6:.2f} MB ({replay / 1e6:.2f} MB of it the "
          f"replay); report written in {took:.1f} s")
    return path, f"**{path.stat().st_size / 1e6:.2f} MB**, written in {took:.1f} s"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--screenshot", type=Path, help="write the duck replay's PNG here")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        ingest([SAMPLE], out / "duck")
        reports = {"duck sample": write(Mission.open(out / "duck"), out, "duck sample")}
        reports["duck sample, 3 declarers"] = write(Mission.open(out / "duck"), out,
                                                    "duck sample, 3 declarers", THREE)
        long = synthetic_mission(np.random.default_rng(6))
        print(f"2-hour mission: {len(long.nav):,} fixes, {len(long.chem):,} chem samples")
        reports["2-hour mission"] = write(long, out, "2-hour mission")
        reports["2-hour mission, 3 declarers"] = write(long, out, "2-hour mission, 3 declarers",
                                                       THREE)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                                         args=LAUNCH_ARGS)
            empty = baseline(browser, out)
            figures = [f"{name}: {size}, " + measure(browser, path, name,
                                                      args.screenshot if k == 0 else None)
                       for k, (name, (path, size)) in enumerate(reports.items())]
            browser.close()
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    print_row("`viewer.py`: the report with its interactive replay in headless chromium "
              "(SIZ_M; 3 declarers: `siz_m`, `likelihood` with its posterior layer, "
              "`upflow_cluster`)", "; ".join(figures) + f"; one empty Bokeh plot {empty}",
              "duck ≤ 2 MB, 2-hour ≤ 10 MB; interactive < 3 s; redraw ≤ 50 ms")


if __name__ == "__main__":
    main()
