"""The HTML report: self-contained (no network resource), figures embedded, text escaped."""

import base64
import re
import struct
from html.parser import HTMLParser

import pandas as pd
import pytest

from cptlogs.errors import CptlogsError
from cptlogs.evaluation import table2
from cptlogs.files.outputs import HTML_META
from cptlogs.replay.declare import declare, declare_if_possible
from cptlogs.replay.sweep import SweepGrid, sweep
from cptlogs.report.html import (
    REPORT_DPI,
    MonteCarloSection,
    SweepSection,
    report_html,
    table_html,
    write_report,
)

IMG = re.compile(r'<img alt="([^"]*)" src="data:image/png;base64,([A-Za-z0-9+/=]+)"[^>]*>')


class Collector(HTMLParser):
    """Every tag with its attributes, and the text, as a browser's parser sees them."""

    def __init__(self):
        super().__init__()
        self.tags, self.text = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


def without_scripts(text):
    """The report's markup and text, its scripts (the replay's code and data) left out."""
    return re.sub(r"<script\b[^>]*>.*?</script>", "", text, flags=re.S)


def parse(text):
    parser = Collector()
    parser.feed(text)
    return parser


def test_report_is_self_contained_and_embeds_the_figures(fig_mission):
    mission = fig_mission()
    text = report_html(mission, declare(mission), dpi=30)
    # Bokeh's inlined library names URLs in its code (none is fetched: the browser test
    # counts requests); the report's own text and markup name none.
    markup = without_scripts(text)
    assert "http://" not in markup and "https://" not in markup
    parsed = parse(text)
    for tag, attrs in parsed.tags:
        for name in ("src", "href"):
            assert not attrs.get(name, "data:").startswith(("http", "//")), (tag, attrs)
    images = IMG.findall(text)
    assert [alt for alt, _ in images] == ["mission map", "flow speed and direction",
                                          "odor hits and LCDPs"]
    for _, data in images:
        assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
    assert [t for t, _ in parsed.tags].count("img") == 3


def test_report_sections_summary_declaration_lcdps_and_provenance(fig_mission):
    mission = fig_mission()
    result = declare(mission)
    text = report_html(mission, result, dpi=30)
    words = " ".join(parse(text).text)
    for heading in ("Summary", "Source declaration (SIZ_M replay)", "Map", "Flow",
                    "Odor hits, LCDPs and SIZ_M evaluations", "Provenance"):
        assert f"<h2>{heading}</h2>" in text
    assert "declared (20.2, 0.2) m at t 38.0 s after 4 LCDPs" in words
    assert "mission    fig-m" in words  # the info summary, as cptlogs info prints it
    assert "eps_m" in words and "n_lcdps_seen" in words
    assert "logs/a.mcap" in words and "ab" * 32 in words and "/x" in words
    rows = re.findall(r"<tr><td class=\"num\">(\d+)</td>", text)
    assert rows == ["1", "2", "3", "4", "5"]  # one LCDP table row per LCDP


def test_provenance_shows_what_ingest_did(fig_mission):
    from cptlogs.dataset.meta import IngestRecord, InputRecord, InputStream

    stream = InputStream(rows=61, start_utc="2026-01-01T00:00:00.000000000Z",
                         end_utc="2026-01-01T00:01:00.000000000Z", time_offset_s=-3600.0)
    record = IngestRecord(
        "default", {"nav": {}, "flow": {"declination_deg": -21.4}, "chem": {},
                    "behavior": {}, "mission": {}},
        (InputRecord("logs/a.mcap", "mcap", -3600.0, {"chem": stream},
                     ("logs/a.mcap: GPS UTC minus ADCP clock: +14425.92 s",)),),
        ("streams overlap for 1 min",))
    mission = fig_mission().with_meta(ingest=record)
    words = " ".join(parse(report_html(mission, declare(mission), dpi=30)).text)
    assert "2026-01-01T00:01:00.000000000Z" in words and "-3600 s" in words
    assert "GPS UTC minus ADCP clock: +14425.92 s" in words
    assert "Ingest profile default: [flow] declination_deg = -21.4." in words
    assert "streams overlap for 1 min" in words
    assert words.count("GPS UTC minus ADCP clock") == 1  # not again in the summary


def test_missing_streams_are_said_not_drawn(fig_mission):
    mission = fig_mission(streams=("nav", "chem"))
    text = report_html(mission, declare_if_possible(mission), dpi=30)
    assert "Not replayed: the mission has no flow stream" in text
    assert "No flow plot: the mission has no flow stream." in text
    assert [alt for alt, _ in IMG.findall(text)] == ["mission map"]


def test_text_from_the_mission_is_escaped(fig_mission):
    mission = fig_mission(mission_id='<script>alert("x")</script>&')
    text = report_html(mission, None, dpi=30)
    assert "<script>" not in text
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;&amp;" in text
    assert table_html(["<a>", "b", "c"], [["x & y", 1.5, None]]) == (
        '<div class="table"><table><tr><th>&lt;a&gt;</th><th>b</th><th>c</th></tr>'
        '<tr><td>x &amp; y</td><td class="num">1.5</td><td></td></tr></table></div>')


def test_sweep_section(fig_mission):
    mission = fig_mission()
    rows = sweep([mission], SweepGrid(eps_m=(1.0, 2.0, 3.0), n_dec=(2, 3)))
    text = report_html(mission, declare(mission), SweepSection(rows, "s.parquet"), dpi=30)
    assert "<h2>Parameter sweep: <code>s.parquet</code></h2>" in text
    assert [alt for alt, _ in IMG.findall(text)][-1] == "sweep heatmap"
    assert "Best 6 combinations" in text and "success_rate" in text


def test_write_report_is_atomic_and_keeps_existing_files(tmp_path):
    path = tmp_path / "r.html"
    one, two = f"{HTML_META}<p>one</p>", f"{HTML_META}<p>two</p>"
    write_report(one, path)
    with pytest.raises(CptlogsError, match="already exists"):
        write_report(two, path)
    assert path.read_text() == one
    write_report(two, path, force=True)
    assert path.read_text() == two and [p.name for p in tmp_path.iterdir()] == ["r.html"]


def png_width(data: bytes) -> int:
    """Width from the PNG IHDR chunk (PNG specification, section 11.2.2)."""
    return struct.unpack(">I", data[16:20])[0]


def montecarlo_section() -> MonteCarloSection:
    runs = pd.DataFrame({"outcome": ["valid", "valid", "spurious", "overtime"],
                         "error_m": [1.0, 3.0, 20.0, float("nan")],
                         "ident_time_s": [80.0, 120.0, float("nan"), float("nan")]})
    campaign = table2.summarize(runs)
    rows = [(name, ours, theirs) for (name, ours), (_, theirs)
            in zip(table2.table_rows(campaign), table2.table_rows(table2.PAPER), strict=True)]
    return MonteCarloSection(runs, campaign, table2.PAPER, rows, "mc")


def test_figures_are_shown_at_a_readable_scale_inside_the_column(fig_mission):
    mission = fig_mission()
    text = report_html(mission, declare(mission), montecarlo=montecarlo_section())
    assert re.search(r"body \{[^}]*max-width: 1100px", text)
    images = re.findall(r'<img alt="([^"]*)" src="data:image/png;base64,([A-Za-z0-9+/=]+)" '
                        r'width="(\d+)" height="(\d+)">', text)
    assert [alt for alt, *_ in images] == ["mission map", "flow speed and direction",
                                           "odor hits and LCDPs",
                                           "Monte Carlo error, time and outcomes"]
    for alt, data, width, _ in images:
        shown, pixels = int(width), png_width(base64.b64decode(data))
        assert shown <= 1100, alt  # inside the text column: not shrunk by max-width
        assert pixels >= 2 * shown, alt  # two image pixels per CSS pixel: sharp on HiDPI
        per_inch = shown * REPORT_DPI / pixels  # CSS px per figure inch
        assert 8 * per_inch / 72 >= 11, alt  # an 8 pt legend is at least 11 CSS px


def test_tables_scroll_or_wrap_inside_the_column(fig_mission):
    mission = fig_mission()
    text = report_html(mission, declare(mission), montecarlo=montecarlo_section(), dpi=30)
    assert text.count("<table>") == text.count('<div class="table"><table>') >= 5
    assert re.search(r"div\.table \{ max-width: 100%; overflow-x: auto; \}", text)
    assert re.search(r"th, td \{[^}]*overflow-wrap: anywhere;", text)  # a SHA-256 wraps
    sha = re.search(r"<td>(ab){32}</td>", text)
    assert sha is not None  # a text cell (which wraps), not a nowrap number cell


def cells(text: str, heading: str) -> dict[str, str]:
    """The ``name -> value`` cells of the two-column table whose header is ``heading``."""
    table = re.search(rf"<th>{heading}</th><th>value</th></tr>(.*?)</table>", text).group(1)
    return dict(re.findall(r"<tr><td>([^<]*)</td><td[^>]*>([^<]*)</td></tr>", table))


def test_tables_give_each_quantity_one_precision_and_yes_or_no(fig_mission):
    mission = fig_mission()
    result = declare(mission)
    text = report_html(mission, result, dpi=30)
    params, results = cells(text, "parameter"), cells(text, "result")
    assert params["eps_m"] == "4.00" and params["lam_s"] == "5.00"
    assert params["threshold"] == "0.200" and params["n_dec"] == "3"
    assert results["declared"] == "yes"
    assert results["t_s"] == "38.00" and results["x_m"] == f"{result.x_m:.2f}"
    assert results["lat"] == f"{result.lat:.7f}" and results["lon"] == f"{result.lon:.7f}"
    assert results["error_m"] == f"{result.error_m:.2f}" and results["n_hits"] == "9"
    lcdps = re.findall(r'<tr><td class="num">(\d)</td>((?:<td[^>]*>[^<]*</td>){8})</tr>', text)
    assert len(lcdps) == 5
    first = re.findall(r"<td[^>]*>([^<]*)</td>", lcdps[0][1])
    assert first == ["4.00", "30.00", "0.00", "90.0", "1.000", "9.00", "n/a", "no"]  # R: none
    assert [re.findall(r"<td[^>]*>([^<]*)</td>", row)[-1] for _, row in lcdps] == \
        ["no", "no", "no", "yes", "yes"]
    assert "True" not in without_scripts(text) and "False" not in without_scripts(text)


def test_the_report_is_the_same_bytes_in_every_process(tmp_path):
    """This process and another with a different hash seed (set and dict orders differ)
    write the duck sample's report, with its replay, byte for byte the same."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from click.testing import CliRunner

    from cptlogs.cli.main import cli
    from cptlogs.ingest import ingest

    duck = Path(__file__).parents[3] / "data_samples" / "duck_mission.mcap"
    ingest([duck], tmp_path / "duck")
    here, there = tmp_path / "here.html", tmp_path / "there.html"
    assert CliRunner().invoke(cli, ["report", str(tmp_path / "duck"), "-o", str(here)]
                              ).exit_code == 0
    seed = "1" if os.environ.get("PYTHONHASHSEED") == "2" else "2"
    other = subprocess.run(
        [sys.executable, "-c", "import sys; print(hash('cptlogs'));"
         "from cptlogs.cli.main import main; main()",
         "report", str(tmp_path / "duck"), "-o", str(there)],
        check=True, env={**os.environ, "PYTHONHASHSEED": seed}, capture_output=True, text=True)
    assert int(other.stdout.split()[0]) != hash("cptlogs")  # another hash seed indeed
    written = [here.read_bytes(), there.read_bytes()]
    assert b"Bokeh" in written[0] and written[0] == written[1]
