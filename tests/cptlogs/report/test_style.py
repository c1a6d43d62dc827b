"""Palette, line styles and scale-bar lengths."""

import pytest

from cptlogs.report import style


def test_known_modes_keep_their_colour_and_unknown_ones_get_unused_colours():
    styles = style.mode_styles(["find", "glide", "reacquire", "find", "loiter"])
    assert list(styles) == ["find", "glide", "reacquire", "loiter"]
    assert styles["find"][0] == style.OKABE_ITO["blue"]
    assert styles["reacquire"][0] == style.OKABE_ITO["bluish green"]
    colours = [c for c, _ in styles.values()]
    assert len(set(colours)) == 4 and set(colours) <= set(style.OKABE_ITO.values())
    assert len({str(s) for _, s in styles.values()}) == 4  # grey-scale: styles differ too


def test_many_unknown_modes_still_get_a_colour():
    styles = style.mode_styles([f"m{i}" for i in range(12)])
    assert len(styles) == 12 and all(c in style.OKABE_ITO.values() for c, _ in styles.values())


@pytest.mark.parametrize(("span", "length"), [(73.0, 10.0), (100.0, 20.0), (30.0, 5.0),
                                              (0.3, 0.05), (5.0, 1.0), (4000.0, 500.0),
                                              (0.0, 1.0), (float("nan"), 1.0)])
def test_scale_bar_length_is_round_and_at_most_a_fifth(span, length):
    assert style.nice_length(span) == pytest.approx(length)
