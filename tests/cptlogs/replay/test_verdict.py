"""``verdict``: on a hand-made comparison whose statistics are worked out by hand (Fisher's
p from the hypergeometric formula), the bootstrap interval, matching by mission id, and the
error paths."""

import math

import numpy as np
import pandas as pd
import pytest

from cptlogs.errors import ReplayError
from cptlogs.replay.compare import COLUMNS, read_compare, write_compare
from cptlogs.replay.verdict import MIN_TIMED_MISSIONS, against_first, bootstrap_ratio, verdict

NAN = math.nan
# (mission, outcome, error_m, ident_time_s) per method.  "cand" is valid on all 5 missions,
# "base" on m1 and m2 only; the times of non-valid rows must be ignored.
CAND = [("m1", "valid", 1.0, 10.0), ("m2", "valid", 2.0, 20.0), ("m3", "valid", 3.0, 30.0),
        ("m4", "valid", 4.0, NAN), ("m5", "valid", 5.0, 60.0)]
BASE = [("m1", "valid", 0.5, 40.0), ("m2", "valid", 1.5, 60.0),
        ("m3", "spurious", 50.0, 1.0), ("m4", "none", NAN, NAN), ("m5", "spurious", 30.0, 2.0)]


def rows(**methods) -> pd.DataFrame:
    """A comparison's rows (:data:`COLUMNS`) for ``method=[(mission, outcome, error, t)]``."""
    out = [{"mission": m, "method": name, "params": "{}", "declared": outcome != "none",
            "t_s": NAN if outcome == "none" else 100.0, "x_m": 0.0, "y_m": 0.0, "lat": NAN,
            "lon": NAN, "error_m": error, "ident_time_s": t, "outcome": outcome}
           for name, table in methods.items() for m, outcome, error, t in table]
    return pd.DataFrame(out, columns=list(COLUMNS))


def fisher_two_sided(a, b, c, d):
    """Two-sided Fisher exact p of [[a, b], [c, d]] from the hypergeometric probabilities:
    the sum of those of every table with the same margins no more probable than this one."""
    row, col, n = a + b, a + c, a + b + c + d

    def prob(x):
        return math.comb(col, x) * math.comb(n - col, row - x) / math.comb(n, row)

    observed = prob(a)
    support = range(max(0, row + col - n), min(row, col) + 1)
    return sum(prob(x) for x in support if prob(x) <= observed * (1 + 1e-9))


def test_statistics_by_hand():
    v = verdict(rows(cand=CAND, base=BASE), "cand", "base", np.random.default_rng(1),
                resamples=2000)
    assert (v.candidate, v.baseline, v.n_missions) == ("cand", "base", 5)
    assert (v.candidate_valid, v.baseline_valid) == (5, 2)
    # margins 5/5 and 7 valid of 10: P(x) = C(7,x) C(3,5-x) / C(10,5); x = 5 and x = 2
    # are the two tables as improbable as the observed one: (21 + 21) / 252 = 1/6
    assert fisher_two_sided(5, 0, 2, 3) == pytest.approx(1 / 6)
    assert v.fisher_p == pytest.approx(1 / 6)
    assert v.candidate_mean_error_m == pytest.approx(3.0)
    assert v.baseline_mean_error_m == pytest.approx(1.0)
    assert v.candidate_mean_ident_s == pytest.approx(30.0)  # (10 + 20 + 30 + 60) / 4
    assert v.baseline_mean_ident_s == pytest.approx(50.0)  # m1, m2; m3 and m5 spurious
    assert v.ident_ratio == pytest.approx(0.6)
    # paired over m1, m2: -30, -40 s; SD 7.07 s, SE 5 s
    assert (v.paired_n, v.paired_mean_diff_s) == (2, pytest.approx(-35.0))
    assert v.paired_se_s == pytest.approx(5.0)
    assert (v.paired_median_diff_s, v.paired_later) == (-35.0, 0)
    # both valid on m1, m2, where the candidate's errors (1, 2 m) are the larger
    assert (v.both_valid, v.candidate_smaller_error) == (2, 0)
    # times on m1, m2, m3, m5 and on m1, m2 only: too few for a bootstrap interval
    assert (v.candidate_timed, v.baseline_timed) == (4, 2)
    assert math.isnan(v.ident_ratio_low) and math.isnan(v.ident_ratio_high)
    assert v.resamples == 2000


def test_fisher_on_an_asymmetric_table():
    # [[4, 0], [1, 3]]: margins 4/4 and 5 valid of 8, p = (5 + 5) / 70
    cand = [(f"m{i}", "valid", 1.0, 10.0) for i in range(4)]
    base = [("m0", "valid", 1.0, 10.0)] + [(f"m{i}", "spurious", 20.0, NAN) for i in (1, 2, 3)]
    v = verdict(rows(cand=cand, base=base), "cand", "base", np.random.default_rng(0), 10)
    assert v.fisher_p == pytest.approx(fisher_two_sided(4, 0, 1, 3)) == pytest.approx(1 / 7)


def test_missions_are_matched_by_id_not_by_order():
    shuffled = rows(cand=CAND[::-1], base=BASE)
    a = verdict(rows(cand=CAND, base=BASE), "cand", "base", np.random.default_rng(3), 500)
    b = verdict(shuffled, "cand", "base", np.random.default_rng(3), 500)
    assert a == b


def test_the_bootstrap_is_reproducible_and_exact_for_a_constant_ratio():
    times = np.random.default_rng(0).uniform(50, 150, (2, 40))
    table = rows(cand=[(f"m{i}", "valid", 1.0, t) for i, t in enumerate(times[0])],
                 base=[(f"m{i}", "valid", 1.0, t) for i, t in enumerate(times[1])])
    one = verdict(table, "cand", "base", np.random.default_rng(7), 1000)
    assert one == verdict(table, "cand", "base", np.random.default_rng(7), 1000)
    other = verdict(table, "cand", "base", np.random.default_rng(8), 1000)
    assert (other.ident_ratio_low, other.ident_ratio_high) != (one.ident_ratio_low,
                                                               one.ident_ratio_high)
    # every mission's candidate time twice the baseline's: every resample's ratio is 2
    base = [(f"m{i}", "valid", 1.0, 10.0 * (i + 1)) for i in range(6)]
    cand = [(m, o, e, 2 * t) for m, o, e, t in base]
    v = verdict(rows(cand=cand, base=base), "cand", "base", np.random.default_rng(0), 300)
    assert (v.ident_ratio_low, v.ident_ratio, v.ident_ratio_high) == pytest.approx((2, 2, 2))


def test_undefined_means_are_nan_and_json_null():
    none = [(m, "none", NAN, NAN) for m, *_ in CAND]
    v = verdict(rows(cand=none, base=BASE), "cand", "base", np.random.default_rng(0), 100)
    assert v.candidate_valid == 0 and math.isnan(v.candidate_mean_error_m)
    assert math.isnan(v.ident_ratio) and math.isnan(v.ident_ratio_low)
    assert v.paired_n == 0 and math.isnan(v.paired_se_s)
    doc = v.to_json()
    assert doc["ident_ratio"] is None and doc["baseline_valid"] == 2


def test_against_first_on_a_written_comparison(tmp_path):
    path = write_compare(rows(base=BASE, cand=CAND, other=CAND), tmp_path / "c.parquet")
    table = read_compare(path)
    verdicts = against_first(table, 4, resamples=100)
    assert [(v.candidate, v.baseline) for v in verdicts] == [("cand", "base"),
                                                             ("other", "base")]
    # each pair draws from its own generator: the same as compared alone
    alone = verdict(table, "cand", "base", np.random.default_rng(4), 100)
    assert verdicts[0] == alone
    assert verdicts[1] == alone.__class__(**{**alone.__dict__, "candidate": "other"})
    assert against_first(rows(base=BASE), 0) == []


@pytest.mark.parametrize(("table", "names", "resamples", "message"), [
    (rows(cand=CAND, base=BASE), ("nosuch", "base"), 10,
     r"the method 'nosuch' is not in the comparison: it holds \['cand', 'base'\]"),
    (rows(cand=CAND, base=BASE), ("cand", "cand"), 10, "'cand' is both the candidate and"),
    (rows(cand=CAND[:4], base=BASE), ("cand", "base"), 10,
     r"'cand' and 'base' are not on the same missions: 0 only in 'cand' \[\], 1 only in "
     r"'base' \['m5'\]"),
    (rows(cand=[*CAND, CAND[0]], base=BASE), ("cand", "base"), 10,
     r"the method 'cand' has several rows for the mission\(s\) \['m1'\]"),
    (rows(cand=CAND, base=BASE), ("cand", "base"), 0, "resamples must be a positive whole"),
])
def test_errors(table, names, resamples, message):
    with pytest.raises(ReplayError, match=message):
        verdict(table, *names, np.random.default_rng(0), resamples)


def test_lines_say_what_one_mission_cannot_give():
    one = verdict(rows(cand=[("m1", "valid", 1.0, 10.0), ("m2", "valid", 2.0, NAN)],
                       base=[("m1", "valid", 0.5, 40.0), ("m2", "spurious", 50.0, 1.0)]),
                  "cand", "base", np.random.default_rng(1), resamples=100)
    text = "\n".join(one.lines())
    assert "nan" not in text.lower()
    assert text.startswith("cand against base on the same 2 missions:\n")
    assert "(smaller in 0 of the 1 mission both declared validly)" in text
    assert text.endswith("  paired over 1 mission with both times: -30.0 s (its standard "
                         "error needs 2 missions), median -30.0 s, cand later in 0 of the "
                         "1 mission")
    none = verdict(rows(cand=[("m1", "none", NAN, NAN)], base=[("m1", "valid", 0.5, 40.0)]),
                   "cand", "base", np.random.default_rng(1), resamples=100)
    text = "\n".join(none.lines())
    assert "nan" not in text.lower()
    assert "on the same 1 mission:" in text and "mean error of the valid n/a against 0.50 m" in text
    assert "mean identification time n/a against 40.0 s: ratio n/a (no bootstrap 95% " \
           "interval: 0 against 1 missions with an identification time, it needs 5 each)" in text
    assert text.endswith("  paired: no mission where both have an identification time")


def one_mission_alone(n: int, k: int) -> float:
    """The chance that a resample of ``n`` missions, ``k`` with a time, holds the time of
    one given mission alone: none of the other ``k - 1`` drawn, less none of the ``k``."""
    return ((n - k + 1) / n) ** n - ((n - k) / n) ** n


def test_the_fewest_timed_missions_keep_one_mission_out_of_the_tail():
    tail = 0.025
    # 2 missions of 2: each alone in 1 resample of 4; 3 of 3: 1 in 27 (3.7 %)
    assert one_mission_alone(2, 2) == pytest.approx(1 / 4)
    assert one_mission_alone(3, 3) == pytest.approx(1 / 27)
    assert one_mission_alone(3, 3) > tail
    # 4 among many is above the tail (3.1 % at 300), 5 is below it whatever n
    assert one_mission_alone(300, 4) == pytest.approx(0.0312, abs=1e-4)
    assert one_mission_alone(300, 4) > tail
    worst = max(one_mission_alone(n, 5) for n in range(5, 20_000))
    assert worst < math.exp(-4) * (1 - math.exp(-1)) < tail
    assert MIN_TIMED_MISSIONS == 5


def test_the_interval_needs_five_timed_missions_per_method():
    rng = np.random.default_rng(0)
    times = rng.uniform(50, 150, (2, 6))
    for k in (MIN_TIMED_MISSIONS - 1, MIN_TIMED_MISSIONS):
        base = [(f"m{i}", "valid", 1.0, times[0, i]) for i in range(6)]
        cand = [(f"m{i}", "valid" if i < k else "spurious", 1.0, times[1, i]) for i in range(6)]
        v = verdict(rows(cand=cand, base=base), "cand", "base", np.random.default_rng(1), 500)
        text = "\n".join(v.lines())
        assert (v.candidate_timed, v.baseline_timed) == (k, 6)
        if k < MIN_TIMED_MISSIONS:
            assert math.isnan(v.ident_ratio_low) and math.isnan(v.ident_ratio_high)
            assert f"ratio {v.ident_ratio:.3f} (no bootstrap 95% interval: 4 against 6 " \
                   "missions with an identification time, it needs 5 each)" in text
        else:
            assert v.ident_ratio_low < v.ident_ratio < v.ident_ratio_high
            assert "(bootstrap 95% interval " in text and "no bootstrap" not in text
    # too few draws nothing from the generator
    gen = np.random.default_rng(2)
    assert all(map(math.isnan, bootstrap_ratio(times[0, :4], times[1, :4], gen, 100)))
    assert gen.integers(0, 1 << 30) == np.random.default_rng(2).integers(0, 1 << 30)
