"""One declarer against another on the same missions: the statistics of a comparison's verdict.

:func:`verdict` reads the rows of a comparison (:func:`cptlogs.replay.compare.compare` or
:func:`~cptlogs.replay.compare.read_compare`) and sets a *candidate* method against a
*baseline*, mission by mission: the valid counts and Fisher's exact test (two-sided) on
their 2 x 2 table, the mean errors of the valid declarations, the ratio of the mean
identification times (candidate over baseline) with a bootstrap 95 % interval over
missions, and the paired difference of the identification times over the missions where
both have one.  Definitions are Table II's (:mod:`cptlogs.evaluation.table2`, via the rows'
``outcome``); ``docs/declarers.md`` ("Comparing declarers") documents them.
"""

import math
from dataclasses import asdict, dataclass
from typing import overload

import numpy as np
import pandas as pd
from scipy.stats import fisher_exact

from cptlogs.errors import ReplayError
from cptlogs.humanfmt import count, measured
from cptlogs.replay.compare import method_groups

RESAMPLES = 10_000
"""Bootstrap resamples of the missions, by default."""
LEVEL = 0.95
"""The bootstrap interval's coverage (its bounds are the 2.5 and 97.5 percentiles)."""
MIN_TIMED_MISSIONS = 5
"""The fewest missions with an identification time, for each method, that the bootstrap
interval needs.  A resample of ``n`` missions, ``k`` of them with a time of a method,
holds the time of one given mission alone (every other draw a mission without a time)
with probability ``((n-k+1)/n)**n - ((n-k)/n)**n``; above the interval's 2.5 % tail, the
bound is that one mission's time, not a spread.  With ``k = 5`` it is at most 1.2 %
whatever ``n`` (its limit, ``exp(-4) * (1 - exp(-1))``); with 4 it reaches 3.1 %
(``n = 300``), with 2 missions of 2 it is 25 %."""
CHUNK_DRAWS = 1_000_000
"""At most this many mission indices are drawn at once (bounds the bootstrap's memory)."""


@dataclass(frozen=True)
class Verdict:
    """``candidate`` against ``baseline`` (method labels) on the same ``n_missions``.

    ``*_valid``: missions declared valid; ``fisher_p``: two-sided Fisher exact p of the
    2 x 2 table valid / not valid x method; ``*_mean_error_m``: mean error of the valid
    declarations (NaN for none); ``*_mean_ident_s``: mean identification time of the valid
    missions with one; ``ident_ratio``: candidate's mean over baseline's, with
    ``ident_ratio_low`` .. ``ident_ratio_high`` its bootstrap 95 % interval over
    ``resamples`` resamples of the missions (those where a mean is undefined left out;
    NaN when ``candidate_timed`` or ``baseline_timed``, the valid missions with an
    identification time, is under :data:`MIN_TIMED_MISSIONS`);
    ``both_valid``: missions both declared valid, ``candidate_smaller_error`` those of them
    where the candidate's error is the smaller; ``paired_*``: candidate minus baseline
    identification time over the ``paired_n`` missions where both have one, its mean, the
    standard error of that mean, its median, and ``paired_later`` the missions where the
    candidate's is the later.
    """

    candidate: str
    baseline: str
    n_missions: int
    candidate_valid: int
    baseline_valid: int
    fisher_p: float
    candidate_mean_error_m: float
    baseline_mean_error_m: float
    both_valid: int
    candidate_smaller_error: int
    candidate_mean_ident_s: float
    baseline_mean_ident_s: float
    candidate_timed: int
    baseline_timed: int
    ident_ratio: float
    ident_ratio_low: float
    ident_ratio_high: float
    resamples: int
    paired_n: int
    paired_mean_diff_s: float
    paired_se_s: float
    paired_median_diff_s: float
    paired_later: int

    def to_json(self) -> dict[str, object]:
        """The fields as a JSON object, NaN as null."""
        return {k: None if isinstance(v, float) and not math.isfinite(v) else v
                for k, v in asdict(self).items()}

    def lines(self) -> list[str]:
        """The verdict in a few lines of text (for the command line); an undefined
        statistic (NaN: no valid declaration, one paired mission) is ``n/a`` or said."""
        c, b, n = self.candidate, self.baseline, self.n_missions
        return [
            f"{c} against {b} on the same {count(n, 'mission')}:",
            f"  valid {self.candidate_valid} of {n} against {self.baseline_valid} of {n} "
            f"(Fisher exact p = {self.fisher_p:.2g}, two-sided)",
            f"  mean error of the valid {measured(self.candidate_mean_error_m, '.2f', 'm')} "
            f"against {measured(self.baseline_mean_error_m, '.2f', 'm')} (smaller in "
            f"{self.candidate_smaller_error} of the {count(self.both_valid, 'mission')} "
            "both declared validly)",
            f"  mean identification time {measured(self.candidate_mean_ident_s, '.1f', 's')} "
            f"against {measured(self.baseline_mean_ident_s, '.1f', 's')}: ratio "
            f"{measured(self.ident_ratio, '.3f')} ({self._interval_text()})",
            self._paired_line(),
        ]

    def _interval_text(self) -> str:
        low, high = self.ident_ratio_low, self.ident_ratio_high
        if min(self.candidate_timed, self.baseline_timed) < MIN_TIMED_MISSIONS:
            return (f"no bootstrap {LEVEL:.0%} interval: {self.candidate_timed} against "
                    f"{self.baseline_timed} missions with an identification time, it needs "
                    f"{MIN_TIMED_MISSIONS} each")
        interval = (f"{low:.3f}-{high:.3f}" if math.isfinite(low) and math.isfinite(high)
                    else "n/a")
        return (f"bootstrap {LEVEL:.0%} interval {interval}, {self.resamples} resamples of "
                "the missions")

    def _paired_line(self) -> str:
        if self.paired_n == 0:
            return "  paired: no mission where both have an identification time"
        se = (f"standard error {self.paired_se_s:.1f} s" if self.paired_n > 1
              else "its standard error needs 2 missions")
        return (f"  paired over {count(self.paired_n, 'mission')} with both times: "
                f"{self.paired_mean_diff_s:+.1f} s ({se}), median "
                f"{self.paired_median_diff_s:+.1f} s, {self.candidate} later in "
                f"{self.paired_later} of the {count(self.paired_n, 'mission')}")


def verdict(rows: pd.DataFrame, candidate: str, baseline: str, rng: np.random.Generator,
            resamples: int = RESAMPLES) -> Verdict:
    """``candidate`` against ``baseline`` (labels of :func:`method_groups`: the method's
    name, with its differing parameters when a name appears with several) in ``rows``;
    ``rng`` draws the bootstrap's resamples.  Raises :class:`ReplayError` for a method not
    in the rows, the same method twice, a mission twice in one method, the two methods not
    on the same missions, or fewer than one resample."""
    if candidate == baseline:
        raise ReplayError(f"the verdict sets a method against another: {candidate!r} is "
                          "both the candidate and the baseline")
    if isinstance(resamples, bool) or not isinstance(resamples, int) or resamples < 1:
        raise ReplayError(f"resamples must be a positive whole number, got {resamples!r}")
    groups = dict(method_groups(rows))
    cand, base = (_by_mission(groups, label) for label in (candidate, baseline))
    _same_missions(cand, base, candidate, baseline)
    cand = cand.loc[base.index]
    cand_valid, base_valid = (t["outcome"].to_numpy() == "valid" for t in (cand, base))
    n = len(cand)
    k_c, k_b = int(cand_valid.sum()), int(base_valid.sum())
    p = float(fisher_exact([[k_c, n - k_c], [k_b, n - k_b]])[1])
    t_c, t_b = (np.where(v, t["ident_time_s"].to_numpy(float), np.nan)
                for v, t in ((cand_valid, cand), (base_valid, base)))
    low, high = bootstrap_ratio(t_c, t_b, rng, resamples)
    both = np.isfinite(t_c) & np.isfinite(t_b)
    diff = t_c[both] - t_b[both]
    e_c, e_b = (t["error_m"].to_numpy(float) for t in (cand, base))
    both_valid = cand_valid & base_valid
    return Verdict(
        candidate=candidate, baseline=baseline, n_missions=n,
        candidate_valid=k_c, baseline_valid=k_b, fisher_p=p,
        candidate_mean_error_m=_mean(e_c[cand_valid]),
        baseline_mean_error_m=_mean(e_b[base_valid]), both_valid=int(both_valid.sum()),
        candidate_smaller_error=int((e_c[both_valid] < e_b[both_valid]).sum()),
        candidate_mean_ident_s=_mean(t_c), baseline_mean_ident_s=_mean(t_b),
        candidate_timed=int(np.isfinite(t_c).sum()), baseline_timed=int(np.isfinite(t_b).sum()),
        ident_ratio=_ratio(t_c, t_b), ident_ratio_low=low, ident_ratio_high=high,
        resamples=resamples, paired_n=int(both.sum()), paired_mean_diff_s=_mean(diff),
        paired_se_s=float(diff.std(ddof=1) / math.sqrt(len(diff))) if len(diff) > 1
        else math.nan,
        paired_median_diff_s=float(np.median(diff)) if len(diff) else math.nan,
        paired_later=int((diff > 0).sum()),
    )


def against_first(rows: pd.DataFrame, seed: int, resamples: int = RESAMPLES) -> list[Verdict]:
    """The :func:`verdict` of every other method in ``rows`` against the first (in the rows'
    order, as :func:`method_groups` labels them).  Each draws from its own
    ``numpy.random.default_rng(seed)``, so a pair's interval is the same whatever other
    methods are compared beside it."""
    labels = [label for label, _ in method_groups(rows)]
    return [verdict(rows, label, labels[0], np.random.default_rng(seed), resamples)
            for label in labels[1:]]


def bootstrap_ratio(t_c: np.ndarray, t_b: np.ndarray, rng: np.random.Generator,
                    resamples: int) -> tuple[float, float]:
    """The bootstrap 95 % interval of ``mean(t_c) / mean(t_b)`` (NaN ignored in each mean),
    resampling the missions (the pairs ``t_c[i], t_b[i]``) with replacement; resamples
    where a mean is undefined are left out; NaN when every one is, or when ``t_c`` or
    ``t_b`` has fewer than :data:`MIN_TIMED_MISSIONS` times (nothing is drawn)."""
    n = len(t_c)
    if min(np.isfinite(t_c).sum(), np.isfinite(t_b).sum()) < MIN_TIMED_MISSIONS:
        return math.nan, math.nan
    per_chunk = max(1, CHUNK_DRAWS // n)
    chunks = []
    for start in range(0, resamples, per_chunk):
        k = rng.integers(0, n, (min(per_chunk, resamples - start), n))
        chunks.append(_ratio(t_c[k], t_b[k], axis=1))
    ratios = np.concatenate(chunks)
    ratios = ratios[np.isfinite(ratios)]
    if not len(ratios):
        return math.nan, math.nan
    tail = (1 - LEVEL) / 2 * 100
    low, high = np.percentile(ratios, [tail, 100 - tail])
    return float(low), float(high)


@overload
def _ratio(t_c: np.ndarray, t_b: np.ndarray, axis: None = None) -> float: ...
@overload
def _ratio(t_c: np.ndarray, t_b: np.ndarray, axis: int) -> np.ndarray: ...
def _ratio(t_c: np.ndarray, t_b: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Mean of ``t_c`` over mean of ``t_b``, NaN ignored; NaN where a mean is undefined or
    the ratio infinite (a baseline mean of 0 s)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        means = [np.nansum(t, axis=axis) / np.isfinite(t).sum(axis=axis) for t in (t_c, t_b)]
        ratio = means[0] / means[1]
    ratio = np.where(np.isfinite(ratio), ratio, np.nan)
    return float(ratio) if axis is None else ratio


def _mean(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(values.mean()) if len(values) else math.nan


def _by_mission(groups: dict[str, pd.DataFrame], label: str) -> pd.DataFrame:
    """The rows of method ``label`` indexed by mission id."""
    if label not in groups:
        raise ReplayError(f"the method {label!r} is not in the comparison: it holds "
                          f"{list(groups)}")
    rows = groups[label]
    twice = rows["mission"][rows["mission"].duplicated()].unique().tolist()
    if twice:
        raise ReplayError(f"the method {label!r} has several rows for the mission(s) "
                          f"{twice[:5]}: a comparison has one row per mission and method")
    return rows.set_index("mission")


def _same_missions(cand: pd.DataFrame, base: pd.DataFrame, candidate: str,
                   baseline: str) -> None:
    only_c = sorted(set(cand.index) - set(base.index))
    only_b = sorted(set(base.index) - set(cand.index))
    if only_c or only_b:
        raise ReplayError(
            f"{candidate!r} and {baseline!r} are not on the same missions: "
            f"{len(only_c)} only in {candidate!r} {only_c[:5]}, {len(only_b)} only in "
            f"{baseline!r} {only_b[:5]}: compare them on the same missions")
