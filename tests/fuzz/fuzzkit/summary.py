"""Tally of fuzz cases per target, printed at the end of a run.

``contract.check`` records every case it judges; the fuzz ``conftest.py``
prints the tally: cases run, passed and failed per target, and the failures
grouped into classes (the reason with numbers and paths masked), each with
its count and the first failing case's label (seed and mutation, or the
hypothesis example) to reproduce it.  ``CPTLOGS_FUZZ_REPORT=FILE`` also
writes every failure, one per line, to FILE.
"""

import os
import re
from dataclasses import dataclass, field

CLASS_CHARS = 110
"""Characters of a failure reason that name its class."""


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


def failure_class(reason: str) -> str:
    """The reason with paths and numbers masked: failures of one kind share it."""
    masked = re.sub(r"/(?:[^\s/']+/)+[^\s']*", "PATH", reason)
    return re.sub(r"\d+(\.\d+)?(e[-+]?\d+)?", "N", masked)[:CLASS_CHARS]


def lines() -> list[str]:
    """The printed summary, one block per target, failure classes by count."""
    out = []
    for target, tally in sorted(TALLIES.items()):
        failed = len(tally.failures)
        out.append(f"{target}: {tally.runs} cases, {tally.runs - failed} passed, {failed} failed")
        classes: dict[str, list[str]] = {}
        for label, reason in tally.failures:
            classes.setdefault(failure_class(reason), []).append(label)
        for name, labels in sorted(classes.items(), key=lambda kv: -len(kv[1])):
            out.append(f"    {len(labels):5d} x {name}\n            first: {labels[0][:200]}")
    _write_report()
    return out


def _write_report() -> None:
    path = os.environ.get("CPTLOGS_FUZZ_REPORT")
    if not path:
        return
    with open(path, "w", encoding="utf-8") as f:
        for target, tally in sorted(TALLIES.items()):
            f.writelines(f"{target}\t{label}\t{reason}\n" for label, reason in tally.failures)
