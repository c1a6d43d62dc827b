"""Hits and LCDPs with their counts, and R of each evaluation against time."""

from pathlib import Path

import pytest

from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.replay.siz import SizParams
from cptlogs.report.layers import outcome_text
from cptlogs.report.lcdpplot import lcdp_figure

SCI = Path(__file__).resolve().parents[3] / "data_samples" / "sci_mission"


def gid(ax, name):
    return ax.findobj(lambda a: a.get_gid() == name)


def test_counts_markers_and_r_curve(fig_mission):
    mission = fig_mission()
    result = declare(mission)
    top, bottom = lcdp_figure(mission, result).axes
    top.figure.canvas.draw()
    assert sorted(gid(top, "lcdp-labels")[0].placed) == [0, 1, 2, 3, 4]
    assert len(gid(top, "hits")[0].get_offsets()) == 9
    assert "9 odor-hit points and 5 LCDPs" in top.get_title(loc="left")
    curve = gid(bottom, "r")[0]
    # evaluated from the 3rd LCDP on (n_ini 3): boxes of LCDPs (1,2,3), (2,3,4) and (2,3,4)
    assert curve.get_xdata().tolist() == [25, 38, 50]
    assert curve.get_ydata()[1:].tolist() == [2.5, 2.5]
    assert curve.get_ydata()[0] == pytest.approx(((30 - 20) ** 2 + 2 ** 2) ** 0.5)
    eps_line = next(ln for ln in bottom.get_lines() if "eps = 4 m" in ln.get_label())
    assert list(eps_line.get_ydata()) == [4, 4]
    assert gid(bottom, "declaring")[0].get_offsets().tolist() == [[38, 2.5], [50, 2.5]]
    assert any("first declaration, t 38.0 s" in ln.get_label() for ln in bottom.get_lines())
    assert bottom.get_ylabel() == "SIZ box diagonal R (m)"


def test_no_declaration_has_no_declaration_line(fig_mission):
    mission = fig_mission()
    _, bottom = lcdp_figure(mission, declare(mission, SizParams(eps_m=1))).axes
    assert not any("first declaration" in ln.get_label() for ln in bottom.get_lines())
    assert len(gid(bottom, "declaring")[0].get_offsets()) == 0


def test_no_hit_at_all_still_draws(fig_mission):
    mission = fig_mission(hits=[])
    top, bottom = lcdp_figure(mission, declare(mission)).axes
    assert "0 odor-hit points and 0 LCDPs" in top.get_title(loc="left")
    assert len(gid(bottom, "r")[0].get_xdata()) == 0


def test_counts_of_one_are_singular(fig_mission):
    # one hit (2 s, nav halfway from x 50 to 30 m), one LCDP; SIZ_M of one LCDP (n_ini =
    # n_dec = n_m = 1) declares at it, lam 5 s later, 20 m from the source at (20, 0)
    mission = fig_mission(hits=[2])
    result = declare(mission, SizParams(n_dec=1, n_m=1, n_ini=1))
    top, bottom = lcdp_figure(mission, result).axes
    assert "1 odor-hit point and 1 LCDP (" in top.get_title(loc="left")
    labels = [h.get_label() for h in bottom.get_legend().legend_handles]
    assert "R at each evaluation (1 of 1 LCDP)" in labels
    assert "R <= eps (1 evaluation)" in labels
    assert outcome_text(result) == "declared (40.0, 0.0) m at t 7.0 s after 1 LCDP, error 20.0 m"
    assert outcome_text(declare(mission)) == "no declaration (1 LCDP, 1 hit)"


def test_title_and_legend_print_the_hit_count_alike():
    mission = ingest(SCI, None).mission
    result = declare(mission)
    assert result.n_hits == 1931  # up to the declaration; four digits, so one separator
    top, _ = lcdp_figure(mission, result).axes
    assert "1,931 odor-hit points and " in top.get_title(loc="left")
    assert "odor hits (1,931)" in [t.get_text() for t in top.get_legend().get_texts()]
