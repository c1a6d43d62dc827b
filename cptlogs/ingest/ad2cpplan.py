"""Which of a Nortek AD2CP file's measurement plans feeds ``flow``, and what the other gives.

A Signature records *burst* profiles (every ping) and/or *averaged* ones (its
own average over an interval); a file with both is a dual-profile file.  Each
plan is read to earth coordinates by ``cptlogs.ingest.ad2cp`` into a
:class:`PlanProfile`; :func:`choose_plan` picks the one for ``flow``
(``[flow] plan``), :func:`with_other_plan` adds the other's cells to
``flow_profile``, and the notes say which, why and what was dropped
(``docs/ingest.md``).
"""

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from cptlogs.errors import IngestError
from cptlogs.flowref import AUTO, NONE
from cptlogs.ingest.adcp import EarthProfile, water_flow
from cptlogs.ingest.profile import FlowSpec

SUFFIXES = {"burst": "", "averaged": "_avg"}
"""DOLfYN's variable suffix of each measurement plan's velocity profiles."""
RECORD_IDS = {"burst": 0x15, "averaged": 0x16}
"""The record ID of each plan's velocity profiles (Nortek's burst and average data records)."""
FILLED = "filled in by DOLfYN for a skipped or damaged ping"
"""The drop reason of an ensemble DOLfYN made up (a status word of 0: ``docs/ingest.md``)."""


@dataclass(frozen=True)
class PlanProfile:
    """One measurement plan's ensembles, in earth coordinates before any reference.

    ``plan`` is ``"burst"`` or ``"averaged"``; ``profile`` holds the ensembles
    DOLfYN decoded from records (``decoded`` in all, ``filled`` of them made
    up by DOLfYN and left out; the file holds ``intact`` records of the
    plan); ``notes`` say how it was read.
    """

    plan: str
    profile: EarthProfile
    decoded: int
    filled: int
    intact: int
    notes: tuple[str, ...]

    @property
    def decoded_note(self) -> str:
        """How many of the plan's intact records DOLfYN returned, when not all ("" else)."""
        if self.decoded >= self.intact:
            return ""
        return f"DOLfYN decoded {self.decoded} of the {self.intact} intact {self.plan} records"

    @property
    def correlated(self) -> bool:
        """Whether some cell is valid as recorded (finite, every beam correlated)."""
        return bool(self.profile.recorded.any())

    @property
    def rate_hz(self) -> float:
        """Ensembles per second over the plan's span (0 with fewer than two)."""
        t_ns = self.profile.time_ns
        span_s = (t_ns[-1] - t_ns[0]) / 1e9 if len(t_ns) > 1 else 0.0
        return (len(t_ns) - 1) / span_s if span_s > 0 else 0.0


def choose_plan(read: dict[str, PlanProfile | IngestError], key: str, path: Path,
                notes: list[str]) -> tuple[PlanProfile, dict[str, PlanProfile | IngestError]]:
    """The plan that feeds ``flow`` and the other one (or why it cannot be read).

    ``read`` holds each plan of the file, read or refused; ``key`` is
    ``[flow] plan``: ``auto`` takes the plan with correlated cells at the
    higher ensemble rate among those that can be rotated to earth.
    """
    if key != "auto" and key not in read:
        raise IngestError(f"{path}: [flow] plan = {key!r} but the file has no {key} velocity "
                          f"profiles (record ID 0x{RECORD_IDS[key]:02X}); it has "
                          f"{' and '.join(read)} ones")
    readable = [p for p in read.values() if isinstance(p, PlanProfile)]
    chosen = read[key] if key != "auto" else max(
        readable, key=lambda p: (p.correlated, p.rate_hz), default=next(iter(read.values())))
    if isinstance(chosen, IngestError):
        raise chosen
    others = {plan: p for plan, p in read.items() if plan != chosen.plan}
    notes.append(_choice_note(chosen, others, key, path))
    return chosen, others


def _choice_note(chosen: PlanProfile, others: dict[str, PlanProfile | IngestError],
                 key: str, path: Path) -> str:
    """Which plan feeds ``flow`` and why."""
    prof = chosen.profile
    head = (f"{chosen.plan} profiles used for flow ({len(prof.time_ns)} ensembles, "
            f"{len(prof.range_m)} cells, {chosen.rate_hz:.3g} Hz)")
    if key != "auto":
        return f"{head}: [flow] plan = {key!r}"
    if not others:
        return f"{head}: the only plan with velocity profiles"
    plan, other = next(iter(others.items()))
    if isinstance(other, IngestError):
        return f"{head}: the {plan} ones cannot be used ({_reason(other, path)})"
    if chosen.correlated and not other.correlated:
        return f"{head}: the {plan} ones have no correlated cell"
    return (f"{head}, {'both' if chosen.correlated else 'neither'} with correlated cells: "
            f"the higher ensemble rate (the {plan} ones {other.rate_hz:.3g} Hz)")


def _reason(err: IngestError, path: Path) -> str:
    return str(err).removeprefix(f"{path}: ")


def with_other_plan(rows: pd.DataFrame, others: dict[str, PlanProfile | IngestError], path: Path,
                spec: FlowSpec, notes: list[str]) -> pd.DataFrame:
    """``rows`` (the ``flow`` plan's cells) with every cell of the other plan, none used.

    The other plan takes the same screens and velocity reference (a named one
    read as ``auto``, ``bins`` as the default: both name the ``flow`` plan).  Its
    ensembles at a time the ``flow`` plan also has are left out, so a time and
    a cell still name one row.
    """
    parts = [rows]
    other_spec = dataclasses.replace(spec, bins=None, reference=NONE if
                                     spec.reference == NONE else AUTO)
    for plan, other in others.items():
        if isinstance(other, IngestError):
            notes.append(f"{plan} profiles left out of flow_profile: {_reason(other, path)}")
            continue
        cells = water_flow(other.profile, path, other_spec, None, [], required=False).profile
        cells["used"] = False
        clash = cells["time_ns"].isin(rows["time_ns"]).to_numpy()
        parts.append(cells[~clash])
        notes.append(_other_note(other, cells[~clash], int(clash.sum())))
    table = pd.concat(parts, ignore_index=True)
    return table.sort_values(["time_ns", "cell"], kind="stable").reset_index(drop=True)


def _other_note(other: PlanProfile, kept: pd.DataFrame, clashing_cells: int) -> str:
    """What of the plan that does not feed ``flow`` is in ``flow_profile`` (``kept``)."""
    n_cells = len(other.profile.range_m)
    extra = [other.decoded_note] * bool(other.decoded_note)
    extra += [f"{other.filled} ensembles {FILLED} left out"] * bool(other.filled)
    extra += [f"{clashing_cells // n_cells} ensembles at a time of the flow plan left "
              "out"] * bool(clashing_cells)
    return (f"{other.plan} profiles in flow_profile too, none used: {len(kept) // n_cells} "
            f"ensembles x {n_cells} cells, {int(kept['good'].sum())} good"
            + "".join(f"; {text}" for text in extra))


def drops_note(used: PlanProfile, kept: int, dropped: dict[str, int]) -> str:
    """Every ensemble DOLfYN decoded of the ``flow`` plan: kept, or dropped and why."""
    drops = " + ".join(f"{count} dropped ({reason})" for reason, count in dropped.items())
    return f"{used.plan} ensembles: {used.decoded} decoded by DOLfYN = {kept} kept + {drops}"
