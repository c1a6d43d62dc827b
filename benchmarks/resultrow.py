"""The row a benchmark adds to the performance table of ``docs/results.md``.

Every benchmark ends by printing its figures as one Markdown row of that table:
``| benchmark, load | figure | target | recorded |``, where *recorded* is today's date
(UTC) and the commit measured (``git rev-parse --short HEAD``, marked ``+changes`` when
tracked files differ from it), so a rerun is pasted over the old row as it is.
"""

import datetime
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def commit() -> str:
    """The short hash of the checked-out commit, ``+changes`` when tracked files differ
    from it, ``unknown`` outside a git checkout."""
    try:
        head = _git("rev-parse", "--short", "HEAD")
        changed = _git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return f"{head}+changes" if changed else head


def _git(*args: str) -> str:
    done = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                          check=True)
    return done.stdout.strip()


def row(benchmark: str, figure: str, target: str, load: tuple[float, ...],
        day: datetime.date, measured: str) -> str:
    """The table row: ``benchmark`` with the 1-minute ``load`` average, ``figure``,
    ``target`` and the ``day`` and commit ``measured``."""
    return (f"| {benchmark}, load {load[0]:.1f} | {figure} | {target} | "
            f"{day.isoformat()}, `{measured}` |")


def print_row(benchmark: str, figure: str, target: str) -> None:
    """Print the row of this run (now, this machine's load, this checkout's commit)."""
    today = datetime.datetime.now(datetime.UTC).date()
    print("docs/results.md row:")
    print(row(benchmark, figure, target, os.getloadavg(), today, commit()))
