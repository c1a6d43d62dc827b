"""Tampered datasets: ``validate`` lists the problem, ``Mission.open`` refuses on one line.

The tamperings (``TAMPERINGS`` in tests/conftest.py) are these:
times reversed or shuffled, NaN/inf in required columns, a flow of NaN, a
negative threshold, numbers stored as text, 50,000 nesting levels, a 0-row table.
"""

import re

import numpy as np
import pytest

from cptlogs import Mission
from cptlogs.dataset.summary import summarize
from cptlogs.dataset.validate import check_mission, validate
from cptlogs.errors import DatasetError


def test_validate_lists_the_problem(tampered):
    path, problem = tampered
    problems = validate(path)
    assert any(re.search(problem, p) for p in problems), problems


def test_open_refuses_with_one_line(tampered):
    path, problem = tampered
    with pytest.raises(DatasetError, match=problem) as caught:
        Mission.open(path)
    assert "\n" not in str(caught.value)


def test_open_names_the_dataset_and_points_to_validate(tmp_path, make_mission, rewrite_table):
    make_mission().write(tmp_path / "m")
    rewrite_table(tmp_path / "m", "chem", lambda d: d.assign(value=d["value"].where(
        d.index != 3, np.inf)))
    with pytest.raises(DatasetError, match=rf"^{re.escape(str(tmp_path / 'm'))} is not a valid "
                       r"dataset: chem: .* \(run `validate` for the list\)$"):
        Mission.open(tmp_path / "m")


def test_open_names_three_problems_and_counts_the_rest(tmp_path, make_mission,
                                                      rewrite_table):
    path = make_mission().write(tmp_path / "m")
    for stream, column in (("nav", "x_m"), ("flow", "east_mps"), ("chem", "value"),
                           ("nav", "y_m")):
        rewrite_table(path, stream, lambda d, c=column: d.assign(**{c: np.nan}))
    assert len(validate(path)) == 4
    with pytest.raises(DatasetError, match=r"; and 1 more \(run `validate` for the list\)$"):
        Mission.open(path)


def test_validate_opens_without_the_check(tmp_path, make_mission, rewrite_table):
    path = make_mission().write(tmp_path / "m")
    rewrite_table(path, "chem", lambda d: d.assign(value=np.where(d.index == 3, np.nan, 1.0)))
    back = Mission.open(path, check=False)
    assert np.isnan(back.chem["value"][3])
    assert check_mission(back) == ["chem: required column 'value' has 1 null or non-finite "
                                   "values"]


def test_a_valid_mission_has_no_problem_and_opens(tmp_path, make_mission):
    path = make_mission().write(tmp_path / "m")
    assert validate(path) == []
    assert summarize(Mission.open(path)).hits == 48  # linspace(0, 1, 60) > 0.2 from i = 12


@pytest.mark.parametrize(("change", "problem"), [
    ({"x_m": None, "y_m": 1.0}, "source: neither x_m/y_m nor lat/lon given"),
    ({"lat": 95.0, "lon": 1.0}, r"source: lat 95.0 outside \[-90, 90\]"),
    ({"lat": 1.0, "lon": 181.0}, r"source: lon 181.0 outside \[-180, 180\]"),
])
def test_source_ranges(tmp_path, make_mission, rewrite_meta, change, problem):
    make_mission().write(tmp_path / "m")
    rewrite_meta(tmp_path / "m", lambda doc: doc["source"].update(change))
    assert any(re.search(problem, p) for p in validate(tmp_path / "m"))
