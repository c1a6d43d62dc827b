"""API reference build time: ``make docs`` from scratch, as ``make test`` runs it.

Runs the Makefile's ``docs`` target with this interpreter (``-o`` keeps make from
reinstalling the venv) into an empty ``build/docs`` and prints the wall time, the CPU
time of the build (user + system of the child processes), the pages written and the
machine's load.  Target: under a minute of CPU, a tenth of the suite's 10 minutes on
the 2-core machine.  Run: ``.venv/bin/python benchmarks/docs.py``.
"""

import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

from resultrow import print_row

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "build" / "docs"


def main() -> None:
    shutil.rmtree(OUT, ignore_errors=True)
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    wall = time.perf_counter()
    subprocess.run(["make", "-s", "-o", ".venv/.installed", "docs", f"PY={sys.executable}"],
                   cwd=ROOT, check=True)
    wall = time.perf_counter() - wall
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = usage.ru_utime + usage.ru_stime
    pages = len(list(OUT.rglob("*.html")))
    print(f"make docs: {wall:.1f} s wall, {cpu:.1f} s CPU, {pages} pages")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print_row("`docs.py`: `make docs` from scratch (every module imported, every "
              "cross-reference checked), wall and CPU (user + system of the build)",
              f"**{wall:.0f} s wall, {cpu:.0f} s CPU**, {pages} pages", "< 60 s CPU")


if __name__ == "__main__":
    main()
