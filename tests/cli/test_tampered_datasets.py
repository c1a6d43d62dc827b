"""Every command that reads a dataset refuses a tampered one: exit 2, one line, no traceback.

A check of structure only would let ``info``, ``declare``, ``plot`` and ``report`` exit 0
with changed answers; these cases also cover inf, a 0-row table, numbers stored as text
and deeply nested JSON.
"""

import re

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli

READERS = {
    "info": ["info", "{m}"],
    "declare": ["declare", "{m}"],
    "plot map": ["plot", "map", "{m}", "-o", "{tmp}/map.png"],
    "report": ["report", "{m}", "-o", "{tmp}/r.html"],
    "sweep": ["sweep", "{m}", "-o", "{tmp}/s.parquet"],
}


def run(args: list[str]):
    return CliRunner().invoke(cli, args)


@pytest.mark.parametrize("command", sorted(READERS))
def test_readers_refuse_a_tampered_dataset(tampered, tmp_path, command):
    path, problem = tampered
    args = [a.format(m=path, tmp=tmp_path) for a in READERS[command]]
    result = run(args)
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("cptlogs: error: ") and result.stderr.count("\n") == 1
    assert re.search(problem, result.stderr), result.stderr
    assert not (tmp_path / "map.png").exists() and not (tmp_path / "r.html").exists()


def test_validate_lists_the_problem_and_exits_2(tampered):
    path, problem = tampered
    result = run(["validate", str(path)])
    assert result.exit_code == 2, result.output
    listed = [line for line in result.stdout.splitlines() if line.startswith("- ")]
    assert any(re.search(problem, line) for line in listed), result.stdout
    assert result.stderr.count("\n") == 1
