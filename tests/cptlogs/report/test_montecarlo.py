"""Monte Carlo figures on a hand-made campaign: histogram counts, band shares, outcomes."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from matplotlib.markers import MarkerStyle

from cptlogs.report.errors import ReportError
from cptlogs.report.html import MONTECARLO_SIZE_IN
from cptlogs.report.montecarlo import montecarlo_figure, read_runs

NAN = float("nan")
# six valid runs, two spurious (12 m and 45 m away), one over-time
RUNS = pd.DataFrame({
    "outcome": ["valid"] * 6 + ["spurious"] * 2 + ["overtime"],
    "error_m": [1.0, 1.5, 3.0, 4.0, 6.0, 9.5, 12.0, 45.0, NAN],
    "ident_time_s": [50.0, 60.0, 70.0, 80.0, 90.0, 100.0, NAN, NAN, NAN],
})
CAMPAIGN = SimpleNamespace(n_runs=9, n_valid=6, n_spurious=2, n_overtime=1, error_mean_m=4.17,
                           error_std_m=3.2, n_within_2_m=2, n_2_5_m=2, n_5_10_m=2,
                           ident_mean_s=75.0, ident_std_s=18.7)
PAPER = SimpleNamespace(n_runs=1000, n_valid=968, n_spurious=31, n_overtime=1,
                        error_mean_m=2.92, error_std_m=1.53, n_within_2_m=342, n_2_5_m=520,
                        n_5_10_m=106, ident_mean_s=104.0, ident_std_s=40.6)


def gid(ax, name):
    return ax.findobj(lambda a: a.get_gid() == name)


def test_histograms_count_the_runs_and_bands_give_both_shares():
    fig = montecarlo_figure(RUNS, CAMPAIGN, PAPER)
    ax_error, ax_time, ax_outcome = fig.axes
    counts = [p.get_height() for p in ax_error.containers[0].patches]
    assert sum(counts) == 8 and len(counts) == 60  # 0.5 m bins to 30 m
    assert counts[-1] == 1  # 45 m lands in the last bin
    assert counts[2] == 1 and counts[3] == 1  # 1.0 and 1.5 m
    bands = {a.get_gid(): a.get_label() for a in ax_error.patches if a.get_gid()}
    assert bands["band-0-2"] == "0-2 m: 33.3 % (paper 35.3 %)"
    assert bands["band-5-10"] == "5-10 m: 33.3 % (paper 11.0 %)"
    legend = [t.get_text() for t in ax_error.get_legend().get_texts()]
    assert bands["band-2-5"] in legend and "10 m: valid / spurious" in legend
    assert "> 30 m in the last bin" in ax_error.get_xlabel()
    assert "mean 4.17 m, STD 3.20 m" in ax_error.get_title(loc="left")
    assert sum(p.get_height() for p in ax_time.containers[0].patches) == 6
    assert any("paper 104.0 s" in line.get_label() for line in ax_time.get_lines())
    assert [p.get_height() for p in ax_outcome.containers[0].patches] == [6, 2, 1]
    paper = gid(ax_outcome, "paper-outcomes")[0]
    np.testing.assert_allclose(paper.get_ydata(), [8.712, 0.279, 0.009])
    assert "9 runs, success rate 66.7 % (paper: 1000 runs, 96.8 %" in fig.get_suptitle()


def test_without_the_paper_nothing_of_it_is_drawn():
    fig = montecarlo_figure(RUNS, CAMPAIGN)
    assert "paper" not in fig.get_suptitle()
    assert not gid(fig.axes[2], "paper-outcomes")
    assert all("paper" not in t.get_text() for t in fig.axes[0].get_legend().get_texts())


def test_read_runs_and_its_errors(tmp_path):
    RUNS.to_parquet(tmp_path / "runs.parquet")
    pd.testing.assert_frame_equal(read_runs(tmp_path / "runs.parquet"), RUNS)
    with pytest.raises(ReportError, match="not a Monte Carlo results directory"):
        read_runs(tmp_path / "none" / "runs.parquet")
    RUNS.drop(columns=["ident_time_s"]).to_parquet(tmp_path / "bad.parquet")
    with pytest.raises(ReportError, match=r"lacks the columns \['ident_time_s'\]"):
        read_runs(tmp_path / "bad.parquet")
    (tmp_path / "junk.parquet").write_bytes(b"junk")
    with pytest.raises(ReportError, match="cannot read Parquet"):
        read_runs(tmp_path / "junk.parquet")


VALID_ONLY = RUNS[RUNS["outcome"] != "spurious"]  # errors up to 9.5 m: a short error axis


def extents(fig, artists):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return [a.get_window_extent(renderer) for a in artists]


@pytest.mark.parametrize("size_in", [(13.0, 4.6), MONTECARLO_SIZE_IN])
@pytest.mark.parametrize("runs", [RUNS, VALID_ONLY])
def test_the_error_legend_is_right_of_the_10_m_line(runs, size_in):
    fig = montecarlo_figure(runs, CAMPAIGN, PAPER, size_in=size_in)
    ax = fig.axes[0]
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    line_x = ax.transData.transform((10.0, 0.0))[0]
    assert legend.x0 > line_x and legend.x1 <= ax.bbox.x1 + 1


def test_no_two_texts_of_the_error_panel_overlap():
    fig = montecarlo_figure(RUNS, CAMPAIGN, PAPER)
    ax = fig.axes[0]
    texts = [t for t in (*ax.texts, *ax.get_legend().get_texts()) if t.get_text()]
    boxes = extents(fig, texts)
    assert len(boxes) >= 5
    for i, a in enumerate(boxes):
        for b in boxes[:i]:
            assert not a.overlaps(b), (a, b)


def test_the_papers_std_band_is_in_the_legend():
    ax = montecarlo_figure(RUNS, CAMPAIGN, PAPER).axes[1]
    band = gid(ax, "paper-std")[0]
    x = band.get_path().transformed(band.get_patch_transform()).vertices[:, 0]
    assert (x.min(), x.max()) == pytest.approx((104.0 - 40.6, 104.0 + 40.6))
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "paper mean ± STD (63.4-144.6 s)" in legend


def drawn_marker_half_height_px(fig, line):
    """How far the drawn markers reach above their centres: the marker's path, scaled by its
    size, plus half its edge (matplotlib draws markers so), independent of the figure code."""
    shape = MarkerStyle(line.get_marker())
    top = shape.get_path().transformed(shape.get_transform()).get_extents().y1
    return (top * line.get_markersize() + line.get_markeredgewidth() / 2) * fig.dpi / 72


def outcome_runs(valid, spurious, overtime):
    return pd.DataFrame({"outcome": ["valid"] * valid + ["spurious"] * spurious
                         + ["overtime"] * overtime,
                         "error_m": 1.0, "ident_time_s": 60.0})


# no over-time run (a bar of height 0); the 973-of-1000 campaign beside the paper's 968 (the
# count a little above the marker, docs/img/montecarlo.png)
@pytest.mark.parametrize("runs", [RUNS[RUNS["outcome"] != "overtime"],
                                  outcome_runs(973, 26, 1)])
def test_every_bar_has_its_count_clear_of_the_papers_marker(runs):
    fig = montecarlo_figure(runs, CAMPAIGN, PAPER)
    ax = fig.axes[2]
    counts = [gid(ax, f"count-{o}")[0] for o in ("valid", "spurious", "overtime")]
    assert [c.get_text() for c in counts] == [
        str((runs["outcome"] == o).sum()) for o in ("valid", "spurious", "overtime")]
    marker = gid(ax, "paper-outcomes")[0]
    fig.canvas.draw()
    half = drawn_marker_half_height_px(fig, marker)
    for text, (mx, my), bar in zip(extents(fig, counts), ax.transData.transform(
            marker.get_xydata()), ax.containers[0].patches, strict=True):
        assert text.y0 >= my + half  # above the paper's marker
        assert text.y0 >= ax.transData.transform((0, bar.get_height()))[1]  # and the bar
        assert text.x0 < mx < text.x1


def test_the_papers_markers_are_drawn_whole():
    fig = montecarlo_figure(RUNS, CAMPAIGN, PAPER)  # the paper's over-time marker at ~0 runs
    ax = fig.axes[2]
    marker = gid(ax, "paper-outcomes")[0]
    fig.canvas.draw()
    half = drawn_marker_half_height_px(fig, marker)
    for _, my in ax.transData.transform(marker.get_xydata()):
        clipped = marker.get_clip_on() and not ax.bbox.y0 <= my - half <= my + half <= ax.bbox.y1
        assert not clipped, (my, half, ax.bbox)


@pytest.mark.parametrize("size_in", [(13.0, 4.6), MONTECARLO_SIZE_IN])
@pytest.mark.parametrize("campaign", [CAMPAIGN, SimpleNamespace(**{**vars(CAMPAIGN),
                                                                    "ident_mean_s": 180.0})])
def test_no_mean_line_crosses_the_time_legend(campaign, size_in):
    fig = montecarlo_figure(RUNS, campaign, PAPER, size_in=size_in)
    ax = fig.axes[1]
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    lines = [ax.transData.transform((line.get_xdata()[0], 0))[0] for line in ax.get_lines()]
    assert len(lines) == 2
    for x in lines:
        assert not legend.x0 <= x <= legend.x1, (x, legend)
    assert ax.bbox.x0 - 1 <= legend.x0 and legend.x1 <= ax.bbox.x1 + 1


def visible_ticks(ax) -> list[float]:
    """The y ticks of the drawn axes inside its limits."""
    ax.figure.canvas.draw()
    low, high = ax.get_ylim()
    return [t for t in ax.get_yticks() if low <= t <= high]


def test_run_counts_are_ticked_at_whole_numbers():
    # nine runs: the error histogram reaches 1 run a bin and the time histogram 2, which
    # an unconstrained axis ticks at 0.2, 0.4, ... and 0.5, 1.5, ...; the bars reach 6
    fig = montecarlo_figure(RUNS, CAMPAIGN, PAPER)
    for ax in fig.axes:
        ticks = visible_ticks(ax)
        assert ax.get_ylabel() == "runs" and len(ticks) >= 2
        assert all(t == int(t) for t in ticks), (ax.get_title(loc="left"), ticks)
