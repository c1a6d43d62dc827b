"""The contract checker itself: it passes a good run and catches each kind of breach."""

from pathlib import Path

import pytest
from fuzzkit.contract import Case, check
from fuzzkit.mutate import Mutation, Piece, mutate
from fuzzkit.runner import Outcome
from fuzzkit.small import write_small_mcap

ERROR = "cptlogs: error: bad input\n"


class FakeWorker:
    """Returns a fixed outcome after applying ``effect`` to the working directory."""

    def __init__(self, outcome: Outcome, effect=None) -> None:
        self.outcome, self.effect = outcome, effect

    def run(self, args, cwd: Path, timeout_s: float = 0) -> Outcome:
        if self.effect is not None:
            self.effect(cwd)
        return self.outcome


def _case(tmp_path: Path, **kwargs) -> Case:
    (tmp_path / "input.log").write_bytes(b"raw log")
    return Case("self-test", "fake", ["ingest"], tmp_path, output=tmp_path / "out", tally=False,
                **kwargs)


def _outcome(code, stderr="", **kwargs) -> Outcome:
    return Outcome(("ingest",), code, "", stderr, **kwargs)


BREACHES = {
    "traceback": (_outcome(1, traceback="Traceback ...\nKeyError: 142"), None, "traceback"),
    "crash": (_outcome(None, crash="worker died with exit code -11"), None, "crash"),
    "exit 1": (_outcome(1, "Error\n"), None, "exit 1"),
    "two error lines": (_outcome(2, ERROR + ERROR), None, "one final error line"),
    "foreign stderr": (_outcome(2, "WARNING:root: Unrecognized ID code\n" + ERROR), None,
                       "not from cptlogs"),
    "refusal leaves tmp": (_outcome(2, ERROR),
                           lambda d: (d / ".out.x1.tmp").mkdir(), "directory changed"),
    "success edits input": (_outcome(0), lambda d: (d / "input.log").write_bytes(b"gone"),
                            "outside the output changed"),
    "success without output": (_outcome(0), None, "no output"),
    "success with a broken dataset": (_outcome(0), lambda d: (d / "out").mkdir(),
                                      "validate rejects"),
}


@pytest.mark.parametrize("name", sorted(BREACHES))
def test_breach_is_caught(name, tmp_path):
    """Each breach of the contract fails the case with a message saying which."""
    outcome, effect, message = BREACHES[name]
    with pytest.raises(AssertionError, match=message):
        check(FakeWorker(outcome, effect), _case(tmp_path))


def test_refusal_of_intact_data_is_caught(tmp_path):
    """A clean refusal still fails when the input holds intact data."""
    with pytest.raises(AssertionError, match=r"refused .* but 3 intact"):
        check(FakeWorker(_outcome(2, ERROR)), _case(tmp_path, must_succeed="3 intact"))


def test_real_ingest_passes(worker, tmp_path):
    """An ordinary ingest of the small log keeps the contract."""
    log = write_small_mcap(tmp_path / "log.mcap", {"origin_lat": "36.0", "origin_lon": "-75.0"})
    outcome = check(worker, Case("self-test", "small log", ["ingest", log, "-o", tmp_path / "out"],
                                 tmp_path, output=tmp_path / "out", tally=False))
    assert outcome.exit_code == 0


def test_mutation_is_reproducible_and_tracks_intact_bytes():
    """The same seed gives the same bytes; a bit flip leaves only the flipped byte damaged."""
    data = bytes(range(256)) * 40
    assert mutate(data, 5).apply(data) == mutate(data, 5).apply(data)
    flip = Mutation(0, "flip", (Piece(0, 10), Piece(new=b"\x00"), Piece(11, len(data))))
    assert flip.intact(0, 10) and flip.intact(11, 100)
    assert not flip.intact(5, 12)
