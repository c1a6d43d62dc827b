"""The paper's Table II from a per-run table: outcomes, error and time statistics.

Pure functions on a per-run DataFrame (one row per run, columns
:data:`RUN_COLUMNS`), such as the one a Monte Carlo campaign (:mod:`cptlogs.sim.montecarlo`)
writes; the report figures read the same records.  Definitions (``docs/montecarlo.md``):

- a run is ``valid`` if it declared within ``radius_m`` (10 m, inclusive) of the
  true source, ``spurious`` if it declared farther away, ``overtime`` if it made
  no declaration by ``t_max_s``;
- the success rate is valid runs over all runs;
- error mean and STD (sample STD, ``ddof=1``) are over the valid runs, and so are
  the error groups ``[0, 2]``, ``(2, 5]``, ``(5, 10]`` m;
- identification time mean and STD are over the valid runs whose vehicle came
  within ``radius_m`` of the source before declaring.

:data:`PAPER` holds the SIZ_M paper's figures (its Table II).
The fidelity table beside the paper's sampling error is :mod:`cptlogs.evaluation.fidelity`; the
summary files holding both, :mod:`cptlogs.evaluation.summary`.
"""

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
import pandas as pd

from cptlogs.errors import DatasetError
from cptlogs.humanfmt import measured

OUTCOMES = ("valid", "spurious", "overtime")
"""The outcomes a run can have (:func:`classify`), in the table's order."""
VALID_RADIUS_M = 10.0
ERROR_EDGES_M = (2.0, 5.0, VALID_RADIUS_M)  # groups [0, 2], (2, 5], (5, 10] m
RUN_COLUMNS = ("seed", "outcome", "decl_x_m", "decl_y_m", "error_m", "decl_t_s",
               "ident_time_s", "total_time_s", "n_hits", "n_lcdps", "returned",
               "flow_p05_mps", "flow_p95_mps", "max_heading_rate_dps", "n_heading_intervals",
               "n_heading_over_10_dps", "max_water_speed_mps", "params_hash")
"""The columns of the per-run table, one row per run."""


def classify(declared: bool, error_m: float, radius_m: float = VALID_RADIUS_M) -> str:
    """One run's outcome: ``valid`` (declared within ``radius_m``), ``spurious`` or ``overtime``."""
    if not declared:
        return "overtime"
    return "valid" if error_m <= radius_m else "spurious"


def identification_time_s(decl_t_s: float, first_within_s: float) -> float:
    """Declaration time minus the first time the vehicle came within ``VALID_RADIUS_M`` of
    the source (both s); NaN when it had not before declaring, or did not declare (NaN)."""
    return decl_t_s - first_within_s if first_within_s <= decl_t_s else math.nan


@dataclass(frozen=True)
class Table2:
    """Table II of a campaign: counts, error (m) and identification time (s) statistics.

    ``n_within_2_m``, ``n_2_5_m``, ``n_5_10_m`` count valid runs by error group;
    ``n_ident`` is the number of valid runs with an identification time (``None``
    where the source does not say, as for the paper).
    """

    n_runs: int
    n_valid: int
    n_spurious: int
    n_overtime: int
    error_mean_m: float
    error_std_m: float
    n_within_2_m: int
    n_2_5_m: int
    n_5_10_m: int
    ident_mean_s: float
    ident_std_s: float
    n_ident: int | None

    @property
    def success_rate(self) -> float:
        """Valid runs over all runs (NaN for an empty campaign)."""
        return self.n_valid / self.n_runs if self.n_runs else math.nan

    def share(self, count: int) -> float:
        """``count`` as a fraction of the valid runs (NaN if there are none)."""
        return count / self.n_valid if self.n_valid else math.nan

    def to_json(self) -> dict[str, Any]:
        """The fields and derived rates as a strict-JSON object (NaN becomes null)."""
        doc = {k: _json_num(v) for k, v in asdict(self).items()}
        doc["success_rate"] = _json_num(self.success_rate)
        for name in ("n_within_2_m", "n_2_5_m", "n_5_10_m"):
            doc[f"share_{name[2:]}"] = _json_num(self.share(getattr(self, name)))
        return doc

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> "Table2":
        """Inverse of :meth:`to_json` (derived rates are recomputed, not read)."""
        try:
            values = {f.name: doc[f.name] for f in fields(cls)}
        except KeyError as err:
            raise DatasetError(f"Table II summary lacks the field {err.args[0]!r}") from err
        for name in ("error_mean_m", "error_std_m", "ident_mean_s", "ident_std_s"):
            values[name] = math.nan if values[name] is None else float(values[name])
        return cls(**values)


PAPER = Table2(n_runs=1000, n_valid=968, n_spurious=31, n_overtime=1, error_mean_m=2.92,
               error_std_m=1.53, n_within_2_m=342, n_2_5_m=520, n_5_10_m=106,
               ident_mean_s=104.0, ident_std_s=40.6, n_ident=None)
"""The SIZ_M paper's Table II (1000 runs)."""


def summarize(runs: pd.DataFrame) -> Table2:
    """Table II of the per-run table ``runs`` (uses ``outcome``, ``error_m``, ``ident_time_s``)."""
    missing = sorted({"outcome", "error_m", "ident_time_s"} - set(runs.columns))
    if missing:
        raise DatasetError(f"per-run table lacks the column(s) {missing}")
    outcome = runs["outcome"].astype(object)
    unknown = sorted(set(outcome) - set(OUTCOMES))
    if unknown:
        raise DatasetError(f"unknown outcome(s) {unknown}: expected one of {list(OUTCOMES)}")
    valid = (outcome == "valid").to_numpy()
    error = runs["error_m"].to_numpy(dtype=float)[valid]
    ident = runs["ident_time_s"].to_numpy(dtype=float)[valid]
    ident = ident[np.isfinite(ident)]
    if np.any(~(error <= VALID_RADIUS_M)):
        raise DatasetError(f"a run marked valid has an error above {VALID_RADIUS_M:g} m or none")
    groups = np.bincount(np.searchsorted(ERROR_EDGES_M, error, side="left"), minlength=3)
    return Table2(
        n_runs=len(runs), n_valid=int(valid.sum()),
        n_spurious=int((outcome == "spurious").sum()),
        n_overtime=int((outcome == "overtime").sum()),
        error_mean_m=_mean(error), error_std_m=_std(error),
        n_within_2_m=int(groups[0]), n_2_5_m=int(groups[1]), n_5_10_m=int(groups[2]),
        ident_mean_s=_mean(ident), ident_std_s=_std(ident), n_ident=len(ident),
    )


def table_rows(table: Table2) -> list[tuple[str, str]]:
    """Table II's columns, in the paper's order, as ``(heading, formatted value)``."""
    t = table
    ident_note = "" if t.n_ident is None or t.n_ident == t.n_valid else f" (n = {t.n_ident})"
    return [
        ("Success rate", f"{_of(t.n_valid, t.n_runs)} ({_pct(t.success_rate)})"),
        ("Spurious / over-time", f"{_of(t.n_spurious, t.n_runs)} / {_of(t.n_overtime, t.n_runs)}"),
        ("Mean and STD of error",
         f"{_num(t.error_mean_m, 2, 'm')}, STD {_num(t.error_std_m, 2, 'm')}"),
        ("Error within 2 m", _group(t, t.n_within_2_m)),
        ("Error within 2-5 m", _group(t, t.n_2_5_m)),
        ("Error within 5-10 m", _group(t, t.n_5_10_m)),
        ("Mean and STD of identification time",
         f"{_num(t.ident_mean_s, 1, 's')}, STD {_num(t.ident_std_s, 1, 's')}{ident_note}"),
    ]


def to_markdown(table: Table2, paper: Table2 = PAPER) -> str:
    """Table II of ``table`` beside ``paper``'s, as Markdown."""
    lines = ["| Table II | this campaign | paper (SIZ_M, 1000 runs) |", "| --- | --- | --- |"]
    for (name, ours), (_, theirs) in zip(table_rows(table), table_rows(paper), strict=True):
        lines.append(f"| {name} | {ours} | {theirs} |")
    return "\n".join(lines) + "\n"


def _mean(values: np.ndarray) -> float:
    return float(values.mean()) if len(values) else math.nan


def _std(values: np.ndarray) -> float:
    return float(values.std(ddof=1)) if len(values) > 1 else math.nan


def _json_num(value: Any) -> Any:
    return None if isinstance(value, float) and math.isnan(value) else value


def _of(count: int, total: int) -> str:
    return f"{count} of {total}"


def _pct(fraction: float) -> str:
    return measured(100.0 * fraction, ".2f", "%")


def _num(value: float, digits: int, unit: str) -> str:
    return measured(value, f".{digits}f", unit)


def _group(table: Table2, count: int) -> str:
    return f"{_of(count, table.n_valid)} ({_pct(table.share(count))})"
