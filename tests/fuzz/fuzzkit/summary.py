"""Tally of fuzz cases per target, printed at the end of a run.

``contract.check`` records every case it judges; the fuzz ``conftest.py``
prints the tally: cases run, passed and failed per target, and the label
(seed and mutation, or hypothesis example) of each failure.
"""

from dataclasses import dataclass, field

SHOWN_FAILURES = 20
"""Failure labels printed per target."""


@dataclass
class Tally:
    """Cases of one target: how many ran and the failures with their reason."""

    runs: int = 0
    failures: list[tuple[str, str]] = field(default_factory=list)


TALLIES: dict[str, Tally] = {}


def record(target: str, label: str, failure: str | None) -> None:
    """Count one case of ``target``; ``failure`` is its first message line, or None."""
    tally = TALLIES.setdefault(target, Tally())
    tally.runs += 1
    if failure is not None:
        tally.failures.append((label, failure))


def lines() -> list[str]:
    """The printed summary, one block per target."""
    out = []
    for target, tally in sorted(TALLIES.items()):
        failed = len(tally.failures)
        out.append(f"{target}: {tally.runs} cases, {tally.runs - failed} passed, {failed} failed")
        out += [f"    {label} -> {reason[:160]}"
                for label, reason in tally.failures[:SHOWN_FAILURES]]
    return out
