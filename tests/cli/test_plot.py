"""``cptlogs plot ...`` and ``cptlogs report`` through click's CliRunner.

The mission (as in test_replay.py): LCDPs at (30,0) (20,1) (21,-1) (19.5,0.5) (40,0) m
in an east flow; with the defaults SIZ_M declares at 38 s the mean of LCDPs 2-4.
"""

import importlib
import json
import re
import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from PIL import Image

from cptlogs import imports
from cptlogs.cli.main import cli
from cptlogs.dataset import Mission, Origin, Source
from cptlogs.replay.sweep import SweepGrid, sweep, write_sweep
from cptlogs.sim.params import SimParams

T0 = pd.Timestamp("2026-01-01T00:00:00Z")
HITS = [2, 3, 4, 10, 11, 20, 30, 33, 45]
NAV = np.array([(0, 50, 0), (4, 30, 0), (11, 20, 1), (20, 21, -1), (33, 19.5, 0.5),
                (45, 40, 0), (60, 60, 0)], dtype=float)
SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"


def at(seconds) -> pd.Series:
    return pd.Series(T0 + pd.to_timedelta(np.asarray(seconds, dtype=float), unit="s"))


def write_mission(path, flow=True):
    t = np.arange(0.0, 61.0)
    streams = {
        "chem": pd.DataFrame({"time": at(t), "value": np.where(np.isin(t, HITS), 1.0, 0.0)}),
        "nav": pd.DataFrame({"time": at(NAV[:, 0]), "x_m": NAV[:, 1], "y_m": NAV[:, 2]}),
        "behavior": pd.DataFrame({"time": at([0, 4, 12]),
                                  "mode": ["find", "track", "reacquire"]}),
    }
    if flow:
        streams["flow"] = pd.DataFrame({"time": at([0, 60]), "east_mps": [1.0, 1.0],
                                        "north_mps": [0.0, 0.0]})
    Mission.build("cli-m", origin=Origin(36.18, -75.75),
                  source=Source(lat=None, lon=None, x_m=20.0, y_m=0.0), **streams).write(path)
    return path


@pytest.fixture
def mission(tmp_path):
    return write_mission(tmp_path / "m")


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize(("command", "size_in"), [("map", (11, 7)), ("flow", (9, 5.5)),
                                                  ("lcdp", (10, 8))])
def test_plot_writes_a_png_of_the_asked_resolution(mission, tmp_path, command, size_in):
    out = tmp_path / f"{command}.png"
    result = run("plot", command, mission, "-o", out, "--dpi", 20)
    assert result.exit_code == 0, result.output
    assert result.stdout == f"wrote {out}\n"
    assert png_size(out) == (round(size_in[0] * 20), round(size_in[1] * 20))


def test_plot_map_svg_and_pdf_by_suffix_and_declare_options(mission, tmp_path):
    svg = tmp_path / "map.svg"
    assert run("plot", "map", mission, "-o", svg, "--estimate", "upflow", "--eps", 2.5,
               "--lam", 6, "--threshold", 0.5, "--n-m", 5, "--n-ini", 2).exit_code == 0
    ET.parse(svg)
    # matplotlib writes each text as paths preceded by a comment holding the text
    assert "<!-- mission cli-m: declared (19.5, 0.5) m at t 39.0 s after 4 LCDPs" in \
        svg.read_text()
    assert "<!-- SIZ_M eps 2.5 m, n_dec 3, n_m 5, n_ini 2, upflow estimate; lam 6 s, " \
        "threshold 0.5 V -->" in svg.read_text()
    pdf = tmp_path / "map.pdf"
    assert run("plot", "map", mission, "-o", pdf).exit_code == 0
    assert pdf.read_bytes()[:5] == b"%PDF-"


def test_default_output_name_and_no_overwrite_without_force(mission, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run("plot", "map", mission, "--dpi", 20).exit_code == 0
    before = Path("map.png").read_bytes()
    again = run("plot", "map", mission, "--dpi", 30)
    assert again.exit_code == 2
    assert again.stderr == ("cptlogs: error: map.png already exists: choose another path, or "
                            "replace it with force (--force)\n")
    assert Path("map.png").read_bytes() == before
    assert run("plot", "map", mission, "--dpi", 30, "--force").exit_code == 0
    assert png_size(Path("map.png")) == (330, 210)


@pytest.mark.parametrize(("args", "message"), [
    (("plot", "map", "{tmp}/nothing"), "not a mission dataset"),
    (("plot", "map", "{m}", "-o", "{tmp}/m.jpg"), "unknown figure format '.jpg'"),
    (("plot", "map", "{m}", "--dpi", 1, "-o", "{tmp}/a.png"),
     "dpi must be between 10 and 1200 dots per inch, got 1.0 (--dpi)"),
    (("plot", "map", "{m}", "--n-dec", 7, "-o", "{tmp}/b.png"), "n_dec (7) must not exceed"),
    (("plot", "lcdp", "{noflow}", "-o", "{tmp}/c.png"), "has no flow stream: a replay needs"),
    (("plot", "flow", "{noflow}", "-o", "{tmp}/d.png"), "has no flow stream: nothing to plot"),
    (("plot", "sweep", "{tmp}/none.parquet", "-o", "{tmp}/e.png"), "cannot read Parquet"),
    (("report", "{tmp}/nothing", "-o", "{tmp}/r.html"), "not a mission dataset"),
])
def test_bad_input_is_one_line_and_exit_2(mission, tmp_path, args, message):
    noflow = write_mission(tmp_path / "noflow", flow=False)
    args = [str(a).format(tmp=tmp_path, m=mission, noflow=noflow) for a in args]
    result = run(*args)
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("cptlogs: error: ") and result.stderr.count("\n") == 1
    assert message in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m", "noflow"]


def test_plot_map_of_a_mission_without_flow_still_draws(tmp_path):
    noflow = write_mission(tmp_path / "noflow", flow=False)
    assert run("plot", "map", noflow, "-o", tmp_path / "map.png", "--dpi", 20).exit_code == 0


def test_plot_flow_with_a_utc_time_axis(mission, tmp_path):
    svg = tmp_path / "flow.svg"
    result = run("plot", "flow", mission, "--time", "utc", "-o", svg)
    assert result.exit_code == 0, result.output
    assert "<!-- time (UTC) -->" in svg.read_text()
    bad = run("plot", "flow", mission, "--time", "hours", "-o", tmp_path / "f.png")
    assert bad.exit_code == 2 and "'hours' is not one of 's', 'utc'" in bad.stderr


def test_plot_sweep_options(mission, tmp_path):
    rows = sweep([Mission.open(mission)], SweepGrid(eps_m=(1.0, 2.0, 3.0), n_dec=(2, 3),
                                                    n_m=(5, 6)))
    write_sweep(rows, tmp_path / "s.parquet")
    out = tmp_path / "s.png"
    result = run("plot", "sweep", tmp_path / "s.parquet", "--x", "n-m", "--y", "eps",
                 "--metric", "error", "--fix", "n-dec=3", "--agg", "best", "-o", out,
                 "--dpi", 20)
    assert result.exit_code == 0, result.output
    assert png_size(out) == (180, 120)
    bad = run("plot", "sweep", tmp_path / "s.parquet", "--fix", "n-dec", "-o", tmp_path / "x.png")
    assert bad.exit_code == 2 and "--fix 'n-dec': expected NAME=VALUE" in bad.stderr
    same = run("plot", "sweep", tmp_path / "s.parquet", "--x", "eps", "--y", "eps_m",
               "-o", tmp_path / "y.png")
    assert same.exit_code == 2 and "the x and y axes are both eps_m" in same.stderr
    unknown = run("plot", "sweep", tmp_path / "s.parquet", "--fix", "n-m=7", "-o",
                  tmp_path / "z.png")
    assert unknown.exit_code == 2
    assert "fixed parameter n-m=7: the sweep has n_m values 5, 6 only (--fix)" in unknown.stderr


def test_report_writes_one_self_contained_file(mission, tmp_path):
    rows = sweep([Mission.open(mission)], SweepGrid(eps_m=(1.0, 4.0)))
    write_sweep(rows, tmp_path / "s.parquet")
    out = tmp_path / "r.html"
    result = run("report", mission, "-o", out, "--sweep", tmp_path / "s.parquet", "--eps", 3)
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    markup = re.sub(r"<script\b[^>]*>.*?</script>", "", text, flags=re.S)  # no Bokeh code
    assert "http://" not in markup and "https://" not in markup
    assert 'id="cptlogs-replay-model"' in text  # the interactive replay (cptlogs[report])
    assert len(re.findall(r'src="data:image/png;base64,', text)) == 4
    assert '<tr><td>eps_m</td><td class="num">3.00</td></tr>' in text
    again = run("report", mission, "-o", out)
    assert again.exit_code == 2 and "already exists" in again.stderr


def test_report_on_the_duck_sample(tmp_path):
    assert run("ingest", SAMPLES / "duck_mission.mcap", "-o", tmp_path / "duck").exit_code == 0
    result = run("report", tmp_path / "duck", "-o", tmp_path / "duck.html")
    assert result.exit_code == 0, result.output
    text = (tmp_path / "duck.html").read_text(encoding="utf-8")
    online = json.loads((SAMPLES / "duck_mission.online.json").read_text())  # the vehicle's
    assert "duck-sample" in text and f"error {online['error_m']:.1f} m" in text


def test_report_with_several_methods_takes_each_ones_parameters_after_its_name(mission,
                                                                             tmp_path):
    out = tmp_path / "r.html"
    result = run("report", mission, "-o", out, "--method", "siz_m:eps_m=3",
                 "--method", "upflow_cluster:k=2")
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    # the hand-worked mission: SIZ_M declares at 38 s; upflow_cluster k=2 at LCDP 3
    # (20, 1) and (21, -1) are 2.24 m apart, within radius_m 4: at its t_eval 25 s
    assert "<h2>Declarers replayed</h2>" in text
    assert re.search(r"<td>siz_m eps_m=3.0</td><td>yes</td><td class=\"num\">38.00</td>",
                     text)
    assert re.search(r"<td>upflow_cluster k=2</td><td>yes</td><td class=\"num\">25.00</td>",
                     text)
    both = run("report", mission, "-o", out, "--force", "--method", "siz_m",
               "--method", "likelihood", "--eps", 3)
    assert both.exit_code == 2
    assert "--eps with several --method: give each method its parameters as --method " \
        "NAME:KEY=VALUE,..." in both.stderr
    twice = run("report", mission, "-o", out, "--force", "--method", "siz_m",
                "--method", "siz_m")
    assert twice.exit_code == 2 and "is given twice" in twice.stderr


def test_report_without_the_report_extra_is_static_and_says_how(mission, tmp_path,
                                                                  monkeypatch):
    real = importlib.import_module

    def import_module(name, *args):  # as without cptlogs[report]: no Bokeh to import
        if name.partition(".")[0] == "bokeh":
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real(name, *args)

    monkeypatch.setattr(imports.importlib, "import_module", import_module)
    result = run("report", mission, "-o", tmp_path / "r.html")
    assert result.exit_code == 0, result.output
    text = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert "<script" not in text and text.count("<img ") == 3
    assert "No interactive replay: " in text and "pip install &#x27;cptlogs[report]&#x27;" in text
    assert "report without its interactive replay" in result.stderr


def write_campaign(path: Path) -> Path:
    """A results directory with a hand-made per-run table (the columns Table II reads)."""
    path.mkdir()
    pd.DataFrame({"outcome": ["valid", "valid", "spurious", "overtime"],
                  "error_m": [1.0, 3.0, 20.0, float("nan")],
                  "ident_time_s": [80.0, 120.0, float("nan"), float("nan")]}
                 ).to_parquet(path / "runs.parquet")
    return path


def test_plot_montecarlo_and_report_section(mission, tmp_path):
    results = write_campaign(tmp_path / "mc")
    out = tmp_path / "mc.png"
    result = run("plot", "montecarlo", results, "-o", out, "--dpi", 20)
    assert result.exit_code == 0, result.output
    assert png_size(out) == (260, 92)
    html = tmp_path / "r.html"
    assert run("report", mission, "--montecarlo", results, "-o", html).exit_code == 0
    text = html.read_text(encoding="utf-8")
    assert f"<h2>Monte Carlo campaign: <code>{results}</code></h2>" in text
    assert "<td>2 of 4 (50.00 %)</td><td>968 of 1000 (96.80 %)</td>" in text
    assert len(re.findall(r'src="data:image/png;base64,', text)) == 4
    bad = run("plot", "montecarlo", mission, "-o", tmp_path / "x.png")
    assert bad.exit_code == 2 and "not a Monte Carlo results directory" in bad.stderr


def write_sim_mission(tmp_path: Path) -> Path:
    """The mission above with the simulator's parameters and three filament snapshots."""
    path = write_mission(tmp_path / "sim")
    doc = json.loads((path / "mission.json").read_text(encoding="utf-8"))
    doc["attributes"] = {"simulator": {"params": SimParams().to_json()}}
    (path / "mission.json").write_text(json.dumps(doc), encoding="utf-8")
    pd.DataFrame({"t_s": [0.0, 10.0, 10.0, 20.0], "x_m": [20.0, 20.0, 25.0, 30.0],
                  "y_m": [0.0, 0.0, 1.0, -1.0], "r_m": [0.1, 0.1, 0.2, 0.3]}
                 ).to_parquet(path / "filaments.parquet")
    return path


def test_plot_plume_figure_and_animation(tmp_path):
    path = write_sim_mission(tmp_path)
    out = tmp_path / "plume.png"
    result = run("plot", "plume", path, "--t", 12, "-o", out, "--dpi", 20)
    assert result.exit_code == 0, result.output
    assert png_size(out) == (200, 120)
    gif = tmp_path / "p.gif"
    result = run("plot", "plume", path, "--animate", gif, "--from", 5, "--no-field")
    assert result.exit_code == 0, result.output
    assert result.stdout == f"wrote {gif} (2 frames)\n"
    with Image.open(gif) as image:
        assert image.n_frames == 2 and image.size == (600, 360)  # 10 x 6 in at 60 dpi


@pytest.mark.parametrize(("args", "message"), [
    ((), "give --t SECONDS for one figure or --animate OUT.gif"),
    (("--t", 1, "--animate", "{tmp}/a.gif"), "give --t SECONDS for one figure"),
    (("--t", 99, "-o", "{tmp}/a.png"), "time 99 s is outside the snapshots (0 .. 20 s) (--t)"),
    (("--animate", "{tmp}/a.png"), "unknown figure format '.png': use one of .gif"),
    (("--animate", "{tmp}/a.gif", "--from", 50), "no snapshot between 50 and 20 s"),
])
def test_plot_plume_bad_input(tmp_path, args, message):
    path = write_sim_mission(tmp_path)
    result = run("plot", "plume", path, *[str(a).format(tmp=tmp_path) for a in args])
    assert result.exit_code == 2 and message in result.stderr, result.output
    assert result.stderr.count("\n") == 1


def svg_paths(svg: Path, gid: str) -> int:
    """The number of paths in the SVG group of that id (0 when there is none)."""
    groups = [g for g in ET.parse(svg).getroot().iter("{http://www.w3.org/2000/svg}g")
              if g.get("id") == gid]
    assert len(groups) <= 1, gid
    return sum(1 for g in groups for _ in g.iter("{http://www.w3.org/2000/svg}path"))


def test_plot_plume_draws_the_simulated_flow_field(tmp_path):
    """A tiny simulated mission: one arrow per drawn grid node of the snapshot nearest --t."""
    params = tmp_path / "p.toml"
    params.write_text("t_max_s = 20.0\nspinup_s = 10.0\n")
    sim = tmp_path / "sim"
    result = run("sim", "run", "--params", params, "--snapshots", 5, "-o", sim)
    assert result.exit_code == 0, result.output
    svg = tmp_path / "p.svg"
    result = run("plot", "plume", sim, "--t", 9, "-o", svg, "--no-field")
    assert result.exit_code == 0, result.output
    # by hand: the frame holds all filaments, the track and the source, 3 m padding; at
    # most 12 arrows of the 5 m grid along its longer side
    fil = pd.read_parquet(sim / "filaments.parquet")
    nav = Mission.open(sim).nav
    x = np.r_[fil.x_m, nav.x_m, 20.0]
    y = np.r_[fil.y_m, nav.y_m, 0.0]
    x0, x1, y0, y1 = x.min() - 3, x.max() + 3, y.min() - 3, y.max() + 3
    step = 5 * int(np.ceil(max(x1 - x0, y1 - y0) / 60))
    flow = pd.read_parquet(sim / "flowfield.parquet")
    nodes = flow[(flow.t_s == 10.0) & (flow.x_m % step == 0) & ((flow.y_m + 50) % step == 0)
                 & flow.x_m.between(x0, x1) & flow.y_m.between(y0, y1)]
    assert len(nodes) > 10 and svg_paths(svg, "flow-field") == len(nodes)
    gif = tmp_path / "p.gif"
    result = run("plot", "plume", sim, "--animate", gif, "--to", 10, "--no-field")
    assert result.exit_code == 0 and result.stdout == f"wrote {gif} (3 frames)\n", result.output


def test_plot_plume_without_a_flowfield_file_draws_no_field_arrows(tmp_path):
    path = write_sim_mission(tmp_path)
    svg = tmp_path / "p.svg"
    result = run("plot", "plume", path, "--t", 12, "-o", svg, "--no-field")
    assert result.exit_code == 0, result.output
    assert svg_paths(svg, "flow-field") == 0 and svg_paths(svg, "flow-at-vehicle") == 1


def test_plot_plume_of_a_field_mission_says_how_to_get_snapshots(mission, tmp_path):
    result = run("plot", "plume", mission, "--t", 1, "-o", tmp_path / "p.png")
    assert result.exit_code == 2
    assert result.stderr == f"cptlogs: error: {mission} has no filament snapshots " \
        "(filaments.parquet): plume figures need a mission simulated with snapshots " \
        "(cptlogs sim run --snapshots EVERY_S)\n"
    # the hint is a real option of sim run
    assert "--snapshots EVERY_S" in run("sim", "run", "--help").stdout


def test_plot_plume_help_examples_run_as_written(tmp_path, monkeypatch):
    """The examples of ``plot plume --help`` are a sequence a user can follow: each runs
    in a fresh directory, in order, and the plume commands draw the simulated mission."""
    help_text = run("plot", "plume", "--help").stdout
    examples = [line.split()[1:] for line in help_text.splitlines()
                if line.strip().startswith("cptlogs ")]
    assert [e[:2] for e in examples] == [["sim", "run"], ["plot", "plume"], ["plot", "plume"]]
    monkeypatch.chdir(tmp_path)
    for args in examples:
        result = CliRunner().invoke(cli, args)
        assert result.exit_code == 0, (args, result.output)
    assert png_size(tmp_path / "plume.png")[0] > 0
    with Image.open(tmp_path / "plume.gif") as image:
        assert image.n_frames == 13  # 0, 10, ..., 120 s
