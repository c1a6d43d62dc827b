"""The comparison figure on hand-made rows: CDF steps, box plot medians and means, bars."""

import json

import numpy as np
import pandas as pd
import pytest

from cptlogs.replay.compare import write_compare
from cptlogs.report.compareplot import compare_figure, error_cdf
from cptlogs.report.errors import ReportError
from cptlogs.report.output import save_figure

NAN = float("nan")
A = json.dumps({"eps_m": 4.0})
B = json.dumps({"p_declare": 0.9})
# method a: four missions, valid at 1 and 3 m (identification 40 and 60 s), spurious at
# 12 m, no declaration; method b: valid at 0.5, 2.5 and 8 m (10, 20, 90 s), none.
ROWS = pd.DataFrame({
    "mission": ["m1", "m2", "m3", "m4"] * 2,
    "method": ["a"] * 4 + ["b"] * 4,
    "params": [A] * 4 + [B] * 4,
    "declared": [True, True, True, False, True, True, True, False],
    "t_s": [50.0, 70.0, 80.0, NAN, 20.0, 30.0, 100.0, NAN],
    "x_m": 0.0, "y_m": 0.0, "lat": NAN, "lon": NAN,
    "error_m": [1.0, 3.0, 12.0, NAN, 0.5, 2.5, 8.0, NAN],
    "ident_time_s": [40.0, 60.0, NAN, NAN, 10.0, 20.0, 90.0, NAN],
    "outcome": ["valid", "valid", "spurious", "none", "valid", "valid", "valid", "none"],
})


def gid(ax, name):
    return ax.findobj(lambda a: a.get_gid() == name)


def test_the_cdf_steps_at_each_error_over_all_missions():
    error, share = error_cdf(ROWS[ROWS["method"] == "a"])
    np.testing.assert_allclose(error, [1.0, 3.0, 12.0])
    np.testing.assert_allclose(share, [0.25, 0.5, 0.75])
    fig = compare_figure(ROWS)
    ax_cdf = fig.axes[0]
    (line,) = gid(ax_cdf, "cdf-b")
    np.testing.assert_allclose(line.get_xdata(), [0.0, 0.5, 2.5, 8.0, 15.0])
    np.testing.assert_allclose(line.get_ydata(), [0.0, 0.25, 0.5, 0.75, 0.75])
    labels = [t.get_text() for t in ax_cdf.get_legend().get_texts()]
    assert labels == ["a: 50.0 % valid", "b: 75.0 % valid"]
    assert [t.get_text() for t in ax_cdf.texts] == ["0-2 m", "2-5 m", "5-10 m"]
    assert fig.get_suptitle() == "2 declarers on the same 4 missions"


def test_times_are_the_valid_missions_and_outcomes_are_counted():
    fig = compare_figure(ROWS)
    _, ax_time, ax_outcome = fig.axes
    (means,) = gid(ax_time, "time-means")
    np.testing.assert_allclose(means.get_ydata(), [50.0, 40.0])
    assert len(gid(ax_time, "times")) == 2
    ticks = [t.get_text() for t in ax_time.get_xticklabels()]
    assert ticks == ["a\n50.0 s (n = 2)", "b\n40.0 s (n = 3)"]
    bars = {c.patches[0].get_gid(): [p.get_height() for p in c] for c in ax_outcome.containers}
    assert bars == {"outcomes-a": [2, 1, 1], "outcomes-b": [3, 0, 1]}


def test_one_name_twice_is_labelled_by_its_parameters_and_a_method_without_valid_rows():
    rows = ROWS.assign(method="siz_m", outcome=ROWS["outcome"].where(ROWS["method"] == "b",
                                                                       "none"))
    fig = compare_figure(rows)
    assert gid(fig.axes[0], "cdf-siz_m eps_m=4.0") and gid(fig.axes[2], "outcomes-siz_m "
                                                                         "p_declare=0.9")
    ticks = [t.get_text() for t in fig.axes[1].get_xticklabels()]
    assert ticks == ["siz_m eps_m=4.0\nnone valid", "siz_m p_declare=0.9\n40.0 s (n = 3)"]


def test_a_method_that_never_declares_is_a_flat_line():
    rows = ROWS.assign(declared=False, outcome="none", error_m=NAN, ident_time_s=NAN)
    fig = compare_figure(rows)
    (line,) = gid(fig.axes[0], "cdf-a")
    np.testing.assert_allclose(line.get_ydata(), [0.0, 0.0])
    assert fig.axes[1].get_xticklabels()[0].get_text() == "a\nnone valid"


def test_a_table_without_the_columns_is_an_error(tmp_path):
    with pytest.raises(ReportError, match=r"lacks the columns \['outcome'\]"):
        compare_figure(ROWS.drop(columns=["outcome"]))


def test_the_figure_saves_from_a_written_comparison(tmp_path):
    from cptlogs.replay.compare import read_compare

    write_compare(ROWS, tmp_path / "c.parquet")
    save_figure(compare_figure(read_compare(tmp_path / "c.parquet")), tmp_path / "c.png")
    assert (tmp_path / "c.png").stat().st_size > 10_000


def test_mission_counts_are_ticked_at_whole_numbers():
    # four missions a method: bars of 1 to 3 missions, which an unconstrained axis ticks
    # at 0.5
    ax = compare_figure(ROWS).axes[-1]
    ax.figure.canvas.draw()
    low, high = ax.get_ylim()
    ticks = [t for t in ax.get_yticks() if low <= t <= high]
    assert ax.get_ylabel() == "missions" and len(ticks) >= 2
    assert all(t == int(t) for t in ticks), ticks
