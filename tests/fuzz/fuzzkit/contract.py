"""The contract every fuzz case must keep, checked by one function.

A command either succeeds (exit 0; an ingest leaves a dataset that
``validate`` accepts and that keeps the facts of :mod:`fuzzkit.facts`) or
refuses (exit 2, exactly one ``cptlogs: error:`` line on stderr, the working
directory exactly as before).  Click's own usage error (an option of the
wrong type: ``Usage:`` ... ``Error: ...``, exit 2) is a refusal too.  No
other exit code, no traceback, no crash; stderr carries only ``cptlogs:``
lines; and nothing outside the output changes: no input byte, no stray
temporary or backup file beside the output.
"""

import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from cptlogs.dataset.validate import validate
from fuzzkit import facts, summary
from fuzzkit.runner import TIMEOUT_S, Outcome, Worker

ERROR_PREFIX = "cptlogs: error:"
LINE_PREFIX = "cptlogs: "


@dataclass(frozen=True)
class Case:
    """One command to run in ``workdir``.

    ``output`` is what the command may create or replace (None: nothing);
    ``dataset`` says the output must be a mission dataset; ``must_succeed``
    (a reason, or None) makes exit 2 a failure too, for inputs that still
    hold intact data; ``must_refuse`` (a reason) makes exit 0 a failure, for
    inputs whose only right answer is an error; ``expect`` runs further
    checks on a successful output.
    """

    target: str
    label: str
    args: list[str]
    workdir: Path
    output: Path | None = None
    dataset: bool = True
    must_succeed: str | None = None
    must_refuse: str | None = None
    expect: Callable[[Path], None] | None = field(default=None, compare=False)
    tally: bool = True


def snapshot(root: Path, skip: Path | None) -> dict[str, str]:
    """Every path under ``root`` (except ``skip`` and below) with its content's hash."""
    state = {}
    for path in sorted(root.rglob("*")):
        if skip is not None and (path == skip or skip in path.parents):
            continue
        rel = str(path.relative_to(root))
        if path.is_symlink():
            state[rel] = f"link:{path.readlink()}"
        elif path.is_file():
            state[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
        else:
            state[rel] = "dir"
    return state


def check(worker: Worker, case: Case, timeout_s: float = TIMEOUT_S) -> Outcome:
    """Run ``case`` and assert the contract; the failure message names the case."""
    everything = snapshot(case.workdir, None)
    outside = snapshot(case.workdir, case.output)
    outcome = worker.run(case.args, case.workdir, timeout_s)
    try:
        _judge(case, outcome, everything, outside)
    except AssertionError as err:
        if case.tally:
            summary.record(case.target, case.label, str(err).splitlines()[0])
        raise AssertionError(f"[{case.target}] {case.label}\n  cptlogs {' '.join(outcome.args)}"
                             f"\n  {err}") from None
    if case.tally:
        summary.record(case.target, case.label, None)
    return outcome


def _judge(case: Case, outcome: Outcome, everything: dict[str, str],
           outside: dict[str, str]) -> None:
    assert outcome.crash is None, f"crash: {outcome.crash}"
    assert outcome.traceback is None, (
        f"traceback: {outcome.traceback.strip().splitlines()[-1]}\n{outcome.traceback}")
    assert outcome.exit_code in (0, 2), (
        f"exit {outcome.exit_code}; stderr: {outcome.stderr[-500:]!r}")
    lines = outcome.stderr.splitlines()
    if outcome.exit_code == 2 and _usage_error(lines):
        _judge_refusal(case, [f"{ERROR_PREFIX} {lines[-1]}"], everything)
        return
    stray = [line for line in lines if not line.startswith(LINE_PREFIX)]
    assert not stray, f"stderr lines not from cptlogs: {stray[:3]}"
    if outcome.exit_code == 2:
        _judge_refusal(case, lines, everything)
    else:
        _judge_success(case, lines, outside)


def _usage_error(lines: list[str]) -> bool:
    """Whether stderr is click's usage error: ``Usage:`` first, ``Error:`` last."""
    return len(lines) >= 2 and lines[0].startswith("Usage: ") and lines[-1].startswith("Error: ")


def _judge_refusal(case: Case, lines: list[str], everything: dict[str, str]) -> None:
    errors = [line for line in lines if line.startswith(ERROR_PREFIX)]
    assert len(errors) == 1 and lines[-1] == errors[0], (
        f"exit 2 needs one final error line; stderr: {lines[-4:]}")
    assert case.must_succeed is None, f"refused ({errors[0]}) but {case.must_succeed}"
    changed = _diff(everything, snapshot(case.workdir, None))
    assert not changed, f"exit 2 but the directory changed: {changed}"


def _judge_success(case: Case, lines: list[str], outside: dict[str, str]) -> None:
    errors = [line for line in lines if line.startswith(ERROR_PREFIX)]
    assert not errors, f"exit 0 with an error line: {errors}"
    assert case.must_refuse is None, f"accepted although {case.must_refuse}"
    changed = _diff(outside, snapshot(case.workdir, case.output))
    assert not changed, f"exit 0 but paths outside the output changed: {changed}"
    if case.output is None:
        return
    assert case.output.exists(), f"exit 0 but no output at {case.output}"
    if case.dataset:
        problems = validate(case.output)
        assert not problems, f"ingest wrote a dataset validate rejects: {problems}"
        wrong = facts.problems(case.output)
        assert not wrong, f"dataset validates but is implausible: {wrong}"
    if case.expect is not None:
        case.expect(case.output)


def _diff(before: dict[str, str], after: dict[str, str]) -> list[str]:
    """Paths added, removed or changed between two snapshots."""
    keys = sorted(set(before) | set(after))
    return [f"{'+' if k not in before else '-' if k not in after else '~'}{k}"
            for k in keys if before.get(k) != after.get(k)]
