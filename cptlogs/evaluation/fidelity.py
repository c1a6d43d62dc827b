"""The fidelity table: a campaign beside the paper, row by row, within sampling error.

Every row of the paper's Table II, the flow range of its Fig. 5(a), the hits and
LCDPs of its Fig. 6(a), its REMUS's turn-rate and speed limits and the run time
its 130 hours imply, each with

- the campaign's value and its 95 % confidence interval at the campaign's ``n``;
- the paper's figure and the 95 % interval its own sampling error implies at *its*
  ``n`` (1000 runs, 968 valid): whether the campaign's value lies inside it;
- a two-sample test of "the campaign and the paper sample the same population"
  (its p-value), which counts both sampling errors;
- the target band (:data:`cptlogs.evaluation.paper.TARGETS`, each with its reason) and whether the
  value meets it.

:func:`fidelity_table` computes the rows from a per-run table
(:data:`cptlogs.evaluation.table2.RUN_COLUMNS`) and, for the Fig. 6(a) rows, observe runs
(:class:`ObserveRun`, made by the simulator; the median of several).
``docs/montecarlo.md`` defines every row, interval and test.
"""

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd
from scipy import stats

from cptlogs.errors import DatasetError
from cptlogs.evaluation.paper import (
    GUIDANCE_TURN_RATE_DPS,
    MAX_TURN_RATE_DPS,
    PAPER_FLOW_MPS,
    PAPER_MAX_SPEED_MPS,
    PAPER_OBSERVE_HITS,
    PAPER_OBSERVE_LCDPS,
    PAPER_RUN_TIME_S,
    TARGETS,
    Band,
    group_band,
)
from cptlogs.evaluation.table2 import PAPER, RUN_COLUMNS, Table2, summarize
from cptlogs.humanfmt import measured

CONFIDENCE = 0.95
"""The level of every interval; tests are two-sided."""
PER_RUNS = 1000
"""Spurious and over-time counts are given per this many runs (the paper's campaign)."""
@dataclass(frozen=True)
class Interval:
    """A closed interval ``[low, high]``."""

    low: float
    high: float

    def contains(self, value: float) -> bool:
        """True when ``value`` lies in the interval."""
        return bool(self.low <= value <= self.high)


@dataclass(frozen=True)
class Test:
    """A two-sample test's ``name``, ``statistic`` and two-sided ``p_value``."""

    name: str
    statistic: float
    p_value: float


@dataclass(frozen=True)
class ObserveRun:
    """One observe run (no stop at the declaration) of ``duration_s``: its hits and LCDPs."""

    seed: int
    duration_s: float
    n_hits: int
    n_lcdps: int


@dataclass(frozen=True)
class Row:
    """One row of the fidelity table; ``value`` and ``paper`` in ``unit``, shown with
    ``digits`` decimals.  ``ci``: the campaign's confidence interval; ``paper_ci``: the
    interval the paper's sampling error implies; ``target``: the row's band (``None``:
    not a target).  ``note``: what the value is taken over, when not obvious."""

    name: str
    unit: str
    digits: int
    value: float
    paper: float | None = None
    ci: Interval | None = None
    paper_ci: Interval | None = None
    test: Test | None = None
    target: Band | None = None
    note: str = ""

    @property
    def inside_paper_ci(self) -> bool | None:
        """Whether the value lies in the paper's interval (``None`` without one)."""
        return None if self.paper_ci is None else self.paper_ci.contains(self.value)

    @property
    def met(self) -> bool | None:
        """Whether the value meets the target (``None`` when the row is not a target)."""
        return None if self.target is None else self.target.contains(self.value)

    def to_json(self) -> dict[str, Any]:
        """The row as strict JSON (NaN becomes null), with ``inside_paper_ci`` and ``met``."""
        doc = _json_clean(asdict(self))
        doc["inside_paper_ci"] = self.inside_paper_ci
        doc["met"] = self.met
        return doc

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> "Row":
        """Inverse of :meth:`to_json`."""
        try:
            return cls(
                name=doc["name"], unit=doc["unit"], digits=int(doc["digits"]),
                value=_float(doc["value"]), paper=doc["paper"],
                ci=_maybe(Interval, doc["ci"]), paper_ci=_maybe(Interval, doc["paper_ci"]),
                test=_maybe(Test, doc["test"]), target=_maybe(Band, doc["target"]),
                note=doc["note"])
        except (KeyError, TypeError, ValueError) as err:
            raise DatasetError(f"not a fidelity row written by cptlogs: {doc!r} ({err})") \
                from err


def fidelity_table(runs: pd.DataFrame, observe: Sequence[ObserveRun] = (),
                   paper: Table2 = PAPER) -> tuple[Row, ...]:
    """The fidelity rows of the per-run table ``runs`` (every :data:`RUN_COLUMNS` but the
    seed and hash), and of the observe runs ``observe`` for Fig. 6(a) (their median; the
    rows are left out without one)."""
    missing = sorted(set(RUN_COLUMNS) - {"seed", "params_hash"} - set(runs.columns))
    if missing:
        raise DatasetError(f"per-run table lacks the column(s) {missing}: it was written by "
                           "an older cptlogs; run the campaign again in a new directory")
    table = summarize(runs)
    valid = (runs["outcome"] == "valid").to_numpy()
    error = runs["error_m"].to_numpy(float)[valid]
    ident = runs["ident_time_s"].to_numpy(float)[valid]
    ident = ident[np.isfinite(ident)]
    rows = [*_outcome_rows(table, paper), *_error_rows(table, paper, error),
            *_sample_rows("identification time", "s", 1, ident, paper.ident_mean_s,
                          paper.ident_std_s, paper.n_ident or paper.n_valid),
            *_vehicle_rows(runs)]
    if observe:
        rows += _observe_rows(observe)
    return tuple(rows)


def _outcome_rows(table: Table2, paper: Table2) -> list[Row]:
    n, n_p = table.n_runs, paper.n_runs
    rows = [Row("success rate", "%", 2, _pct(table.n_valid, n), _pct(paper.n_valid, n_p),
                _scaled(binomial_interval(table.n_valid, n), 100.0),
                _scaled(binomial_interval(paper.n_valid, n_p), 100.0),
                _fisher(table.n_valid, n, paper.n_valid, n_p), TARGETS["success rate"],
                f"{table.n_valid} of {n}")]
    for name, count, count_p, target in (
            ("spurious", table.n_spurious, paper.n_spurious, TARGETS["spurious"]),
            ("over-time", table.n_overtime, paper.n_overtime, TARGETS["over-time"])):
        per = PER_RUNS / n if n else math.nan
        rows.append(Row(name, f"per {PER_RUNS} runs", 1, count * per,
                        count_p * PER_RUNS / n_p, _scaled(poisson_interval(count), per),
                        _scaled(poisson_interval(count_p), PER_RUNS / n_p),
                        poisson_rate_test(count, n, count_p, n_p), target,
                        f"{count} of {n}"))
    return rows


def _error_rows(table: Table2, paper: Table2, error: np.ndarray) -> list[Row]:
    rows = _sample_rows("error", "m", 2, error, paper.error_mean_m, paper.error_std_m,
                        paper.n_valid)
    counts = np.array([table.n_within_2_m, table.n_2_5_m, table.n_5_10_m])
    counts_p = np.array([paper.n_within_2_m, paper.n_2_5_m, paper.n_5_10_m])
    n, n_p = table.n_valid, paper.n_valid
    for name, count, count_p in zip(("error within 2 m", "error within 2-5 m",
                                     "error within 5-10 m"), counts, counts_p, strict=True):
        share_p = _pct(count_p, n_p)
        rows.append(Row(name, "% of valid", 2, _pct(count, n), share_p,
                        _scaled(binomial_interval(count, n), 100.0),
                        _scaled(binomial_interval(count_p, n_p), 100.0),
                        _fisher(count, n, count_p, n_p),
                        group_band(share_p),
                        f"{count} of {n}"))
    gof = groups_test(counts, counts_p / n_p)
    rows.append(Row("error groups vs the paper's shares, chi-square", "", 2,
                    gof.statistic if gof else math.nan, test=gof, note="2 degrees of freedom"))
    return rows


def _sample_rows(name: str, unit: str, digits: int, values: np.ndarray, mean_p: float,
                 std_p: float, n_p: int) -> list[Row]:
    n = len(values)
    mean, std = _mean(values), _std(values)
    kurt = kurtosis(values)
    note = f"n = {n}"
    return [
        Row(f"mean {name}", unit, digits, mean, mean_p, mean_interval(mean, std, n),
            mean_interval(mean_p, std_p, n_p), welch_test(mean, std, n, mean_p, std_p, n_p),
            TARGETS[f"mean {name}"], note),
        Row(f"STD of {name}", unit, digits, std, std_p, std_interval(std, n, kurt),
            std_interval(std_p, n_p, kurt), std_test(std, n, std_p, n_p, kurt),
            TARGETS[f"STD of {name}"],
            f"{note}, kurtosis {_fmt(kurt, 2)}"),
    ]


def _vehicle_rows(runs: pd.DataFrame) -> list[Row]:
    low = runs["flow_p05_mps"].to_numpy(float)
    high = runs["flow_p95_mps"].to_numpy(float)
    intervals = runs["n_heading_intervals"].to_numpy(float)
    over = runs["n_heading_over_10_dps"].to_numpy(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = 100.0 * (1.0 - over / intervals)
    pooled = 100.0 * (1.0 - over.sum() / intervals.sum()) if intervals.sum() else math.nan
    band = TARGETS["flow speed"]
    flow_note = f"median over {np.isfinite(low).sum()} runs"
    total = runs["total_time_s"].to_numpy(float)
    return [
        Row("flow speed at the vehicle, 5th percentile", "m/s", 3, _median(low),
            PAPER_FLOW_MPS[0], target=band, note=flow_note),
        Row("flow speed at the vehicle, 95th percentile", "m/s", 3, _median(high),
            PAPER_FLOW_MPS[1], target=band, note=flow_note),
        Row("largest heading rate", "deg/s", 1, _max(runs["max_heading_rate_dps"]),
            MAX_TURN_RATE_DPS, target=TARGETS["largest heading rate"], note="of all runs"),
        Row(f"10 Hz intervals with heading rate ≤ {GUIDANCE_TURN_RATE_DPS:g} deg/s", "%", 2,
            _min(share), target=TARGETS["heading rate within guidance"],
            note=f"least run; all runs pooled {_fmt(pooled, 2)} %"),
        Row("largest speed through the water", "m/s", 3, _max(runs["max_water_speed_mps"]),
            PAPER_MAX_SPEED_MPS, target=TARGETS["largest speed"], note="of all runs"),
        Row("mean run time", "s", 1, _mean(total), PAPER_RUN_TIME_S,
            mean_interval(_mean(total), _std(total), len(total)),
            note="not a target: the paper's 130 h / 1000 runs"),
    ]


def _observe_rows(observe: Sequence[ObserveRun]) -> list[Row]:
    hits = np.array([run.n_hits for run in observe], dtype=float)
    lcdps = np.array([run.n_lcdps for run in observe], dtype=float)
    durations = sorted({f"{run.duration_s:g}" for run in observe})
    seeds = [run.seed for run in observe]
    if len(observe) == 1:
        note = f"one {durations[0]} s observe run, seed {seeds[0]}"
    else:
        note = (f"median of {len(observe)} observe runs of {'/'.join(durations)} s, seeds "
                f"{min(seeds)}-{max(seeds)}")
    return [Row("odor-hit samples of an observe run", "", 0, float(np.median(hits)),
                float(PAPER_OBSERVE_HITS), target=TARGETS["observe hits"],
                note=_range_note(note, hits)),
            Row("LCDPs of an observe run", "", 0, float(np.median(lcdps)),
                float(PAPER_OBSERVE_LCDPS), target=TARGETS["observe LCDPs"],
                note=_range_note(note, lcdps))]


def _range_note(note: str, values: np.ndarray) -> str:
    """``note``, and the range of ``values`` when there are several."""
    if len(values) < 2:
        return note
    return f"{note}, range {values.min():.0f}-{values.max():.0f}"


def binomial_interval(k: int, n: int, confidence: float = CONFIDENCE) -> Interval | None:
    """The exact (Clopper-Pearson) interval of a proportion ``k / n`` (``None`` if ``n = 0``)."""
    if n == 0:
        return None
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence, method="exact")
    return Interval(float(ci.low), float(ci.high))


def poisson_interval(k: int, confidence: float = CONFIDENCE) -> Interval:
    """The exact (Garwood) interval of a Poisson mean from one count ``k``."""
    alpha = 1.0 - confidence
    low = 0.0 if k == 0 else stats.chi2.ppf(alpha / 2, 2 * k) / 2
    return Interval(float(low), float(stats.chi2.ppf(1 - alpha / 2, 2 * k + 2) / 2))


def mean_interval(mean: float, std: float, n: int,
                  confidence: float = CONFIDENCE) -> Interval | None:
    """Student's t interval of a mean from the sample ``mean``, ``std`` and ``n``."""
    if n < 2 or math.isnan(std):
        return None
    half = stats.t.ppf(0.5 + confidence / 2, n - 1) * std / math.sqrt(n)
    return Interval(mean - half, mean + half)


def kurtosis(values: np.ndarray) -> float:
    """The sample kurtosis ``m4 / m2**2`` (3 for a normal population; NaN below 4 values
    or when they are all equal)."""
    if len(values) < 4 or np.ptp(values) == 0:
        return math.nan
    return float(stats.kurtosis(values, fisher=False, bias=True))


def _log_var_variance(n: int, kurt: float) -> float:
    """The large-sample variance of ``ln s**2`` for ``n`` values of kurtosis ``kurt``."""
    return (kurt - (n - 3) / (n - 1)) / n


def std_interval(std: float, n: int, kurt: float,
                 confidence: float = CONFIDENCE) -> Interval | None:
    """The interval of an STD from ``ln s**2``'s large-sample variance for values of
    kurtosis ``kurt`` (for ``kurt = 3``, normal values, it is the chi-square interval)."""
    if n < 4 or math.isnan(std) or math.isnan(kurt):
        return None
    half = stats.norm.ppf(0.5 + confidence / 2) * math.sqrt(_log_var_variance(n, kurt)) / 2
    return Interval(std * math.exp(-half), std * math.exp(half))


def std_test(std: float, n: int, std_p: float, n_p: int, kurt: float) -> Test | None:
    """Two-sample test of equal STDs on ``ln s**2``, both samples of kurtosis ``kurt``."""
    if n < 4 or math.isnan(std) or math.isnan(kurt) or std == 0:
        return None
    z = (math.log(std**2) - math.log(std_p**2)) / \
        math.sqrt(_log_var_variance(n, kurt) + _log_var_variance(n_p, kurt))
    return Test("log-variance z", z, float(2 * stats.norm.sf(abs(z))))


def welch_test(mean: float, std: float, n: int, mean_p: float, std_p: float,
               n_p: int) -> Test | None:
    """Welch's two-sample t test of equal means from the samples' means, STDs and sizes."""
    if n < 2 or math.isnan(std):
        return None
    result = stats.ttest_ind_from_stats(mean, std, n, mean_p, std_p, n_p, equal_var=False)
    return Test("Welch t", float(result.statistic), float(result.pvalue))


def _fisher(k: int, n: int, k_p: int, n_p: int) -> Test | None:
    """Fisher's exact test of equal proportions ``k / n`` and ``k_p / n_p`` (odds ratio)."""
    if n == 0:
        return None
    result = stats.fisher_exact([[k, n - k], [k_p, n_p - k_p]])
    return Test("Fisher exact", float(result.statistic), float(result.pvalue))


def poisson_rate_test(k: int, n: int, k_p: int, n_p: int) -> Test | None:
    """Exact test of equal Poisson rates per run, ``k`` in ``n`` runs vs ``k_p`` in ``n_p``:
    given ``k + k_p``, ``k`` is binomial with ``p = n / (n + n_p)``."""
    if n == 0 or k + k_p == 0:
        return None
    result = stats.binomtest(int(k), int(k + k_p), n / (n + n_p))
    return Test("exact Poisson ratio", k / n / (k_p / n_p) if k_p else math.nan,
                float(result.pvalue))


def groups_test(counts: npt.ArrayLike, shares: npt.ArrayLike) -> Test | None:
    """Chi-square goodness of fit of ``counts`` to the expected ``shares`` (summing to 1)."""
    observed = np.asarray(counts, dtype=float)
    if observed.sum() == 0:
        return None
    result = stats.chisquare(observed, observed.sum() * np.asarray(shares, dtype=float))
    return Test("chi-square", float(result.statistic), float(result.pvalue))


def to_markdown(rows: Sequence[Row]) -> str:
    """The rows as a Markdown table."""
    lines = ["| fidelity | this campaign | 95 % CI | paper | paper's 95 % interval "
             "| in it | test: p | target | met |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        name = f"{r.name}, {r.unit}" if r.unit else r.name
        name += f" ({r.note})" if r.note else ""
        test = "" if r.test is None else f"{r.test.name}: {_p(r.test.p_value)}"
        lines.append(" | ".join([
            f"| {name}", _fmt(r.value, r.digits), _interval(r.ci, r.digits),
            "" if r.paper is None else _fmt(r.paper, r.digits),
            _interval(r.paper_ci, r.digits), _yes(r.inside_paper_ci), test,
            _band(r.target, r.digits), _yes(r.met)]) + " |")
    return "\n".join(lines) + "\n"


def _pct(count: int, total: int) -> float:
    return 100.0 * count / total if total else math.nan


def _scaled(interval: Interval | None, factor: float) -> Interval | None:
    if interval is None or math.isnan(factor):
        return None
    return Interval(interval.low * factor, interval.high * factor)


def _mean(values: np.ndarray) -> float:
    return float(np.mean(values)) if len(values) else math.nan


def _std(values: np.ndarray) -> float:
    return float(np.std(values, ddof=1)) if len(values) > 1 else math.nan


def _median(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if len(finite) else math.nan


def _max(values: Any) -> float:
    values = np.asarray(values, dtype=float)
    return float(np.max(values)) if len(values) else math.nan


def _min(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.min(finite)) if len(finite) else math.nan


def _fmt(value: float, digits: int) -> str:
    return measured(value, f".{digits}f")


def _interval(interval: Interval | None, digits: int) -> str:
    if interval is None:
        return ""
    return f"{_fmt(interval.low, digits)}-{_fmt(interval.high, digits)}"


def _band(band: Band | None, digits: int) -> str:
    if band is None:
        return "not a target"
    if band.low is None:
        return f"≤ {band.high:g}"
    if band.high is None:
        return f"≥ {band.low:g}"
    return f"{_fmt(band.low, digits)}-{_fmt(band.high, digits)}"


def _p(p: float) -> str:
    return measured(p, ".2g")


def _yes(flag: bool | None) -> str:
    return "" if flag is None else ("yes" if flag else "no")


def _json_clean(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _json_clean(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _float(value: Any) -> float:
    return math.nan if value is None else float(value)


def _maybe(cls: type, doc: dict[str, Any] | None) -> Any:
    if doc is None:
        return None
    if cls is Test:
        return Test(doc["name"], _float(doc["statistic"]), _float(doc["p_value"]))
    if cls is Interval:
        return Interval(_float(doc["low"]), _float(doc["high"]))
    return cls(**doc)
