"""The benchmarks print their figures as rows of the performance table of docs/results.md."""

import datetime
import importlib.util
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = ROOT / "benchmarks"


def resultrow():
    spec = importlib.util.spec_from_file_location("resultrow", BENCHMARKS / "resultrow.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def performance_header() -> str:
    text = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    return text.split("## Performance\n", 1)[1].split("\n| benchmark |", 1)[1].split("\n")[0]


def test_a_row_has_the_cells_of_the_performance_table():
    line = resultrow().row("`x.py`: a case", "**1.00 s**", "< 2 s", (1.26, 0.5, 0.4),
                           datetime.date(2026, 12, 24), "abc1234")
    assert line == "| `x.py`: a case, load 1.3 | **1.00 s** | < 2 s | 2026-12-24, `abc1234` |"
    header = "| benchmark |" + performance_header()
    assert header == "| benchmark | figure | target | recorded |"
    assert line.count(" | ") == header.count(" | ")


def test_the_commit_is_the_checked_out_one():
    full = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout.strip()
    measured = resultrow().commit()
    assert re.fullmatch(r"[0-9a-f]{7,40}(\+changes)?", measured)
    assert full.startswith(measured.removesuffix("+changes"))


def test_every_benchmark_prints_its_row():
    # A benchmark is a script; its helper modules (resultrow, the reference kernel) are not.
    scripts = sorted(p for p in BENCHMARKS.glob("*.py")
                     if 'if __name__ == "__main__":' in p.read_text(encoding="utf-8"))
    assert len(scripts) >= 8
    silent = [p.name for p in scripts if "print_row(" not in p.read_text(encoding="utf-8")]
    assert silent == []
