"""Numbers, counts and durations as people write them (hand-computed cases)."""

import math

import pytest

from cptlogs.humanfmt import count, duration, noun, number, offset_s, rate_hz


@pytest.mark.parametrize(("value", "text"), [
    (10.0, "10"), (2 / 3, "0.67"), (1.5, "1.5"), (1234.4, "1234"), (-0.05, "-0.05"),
    (0.0, "0"), (100.0, "100"), (9.996, "10"), (0.1, "0.1"), (-0.0004, "-0.0004"),
    (math.nan, "nan"), (math.inf, "inf"),
])
def test_number_keeps_two_significant_digits(value, text):
    assert number(value) == text


def test_number_with_more_digits():
    assert number(2 / 3, significant=4) == "0.6667"
    assert number(12.34, significant=3) == "12.3"


@pytest.mark.parametrize(("n", "text"), [(0, "0 gaps"), (1, "1 gap"), (2, "2 gaps"),
                                         (2736, "2,736 gaps"), (1000000, "1,000,000 gaps")])
def test_count_is_singular_only_for_one(n, text):
    assert count(n, "gap") == text


def test_count_with_an_irregular_plural():
    assert count(1, "was", "were") == "1 was" and count(3, "was", "were") == "3 were"
    assert noun(1, "duplicate") == "duplicate" and noun(4, "duplicate") == "duplicates"


@pytest.mark.parametrize(("seconds", "text"), [(275831415.36, "+275831415.36 s"),
                                               (-3600.0, "-3600 s"), (0.1, "+0.1 s")])
def test_offset_keeps_the_sign_and_every_digit_given(seconds, text):
    assert offset_s(seconds) == text


@pytest.mark.parametrize(("seconds", "text"), [
    (0.0, "0 s"), (12.34, "12.3 s"), (0.25, "0.25 s"), (59.7, "1 min"),
    (212.3, "3 min 32 s"), (180.0, "3 min"),
    (3 * 3600 + 12 * 60 + 10, "3 h 12 min"), (3599.7, "1 h"),
    (2 * 86400 + 5 * 3600 + 100, "2 d 5 h"),
    # the 8.7 years between duck_mission.mcap and winriver01.PD0:
    # 275831630.7 s / (365.2425 * 86400 s) = 8.7405...
    (275831630.7, "8.7 years"), (365.2425 * 86400, "1 year"),
    (-90.0, "-1 min 30 s"), (math.nan, "unknown"),
])
def test_duration_in_the_two_largest_units(seconds, text):
    assert duration(seconds) == text


@pytest.mark.parametrize(("hz", "text"), [(10.0, "10 Hz"), (0.666667, "0.67 Hz"),
                                          (None, "-"), (0.0, "-")])
def test_rate(hz, text):
    assert rate_hz(hz) == text


def test_measured_gives_the_unit_after_a_space_and_n_a_alone_for_nan():
    from cptlogs.humanfmt import measured

    assert measured(1.234, ".2f", "m") == "1.23 m"
    assert measured(0.5, ".3f") == "0.500"
    assert measured(12.3456, ".2f", "%") == "12.35 %"
    assert measured(float("nan"), ".2f", "m") == "n/a"


def test_latlon_gives_hemispheres_and_five_decimals():
    from cptlogs.humanfmt import latlon

    assert latlon(36.1832991, -75.7497645) == "36.18330 N 75.74976 W"
    assert latlon(-33.9, 151.2) == "33.90000 S 151.20000 E"
    assert latlon(0.0, 0.0) == "0.00000 N 0.00000 E"
