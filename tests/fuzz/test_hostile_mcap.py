"""Hand-made hostile MCAP logs that byte mutation does not reach, against the contract.

Deeply nested JSON (a segfault in the JSON parser must not pass unseen: the
worker process reports it) and message times at or beyond 2**63 ns.
"""

import pytest
from fuzzkit.contract import Case, check
from fuzzkit.small import T0_NS, write_small_mcap

DEPTH = 100_000


def _nested(depth: int) -> bytes:
    return b'{"lat": 36.0, "lon": -75.0, "x": ' + b'[' * depth + b']' * depth + b'}'


HOSTILE = {
    "nested json 100000 levels": [("/nav", T0_NS, _nested(DEPTH))],
    "log_time 2**63": [("/fluorometer", 2**63, b'{"value": 0.5}')],
    "log_time 2**64-1": [("/adcp", 2**64 - 1, b'{"east": 1.0, "north": 0.0}')],
    "payload not JSON": [("/nav", T0_NS, b"\xff\xfe{")],
    "value 1e400": [("/fluorometer", T0_NS + 1, b'{"value": 1e400}')],
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_message(name, worker, tmp_path):
    """The small log plus one hostile message."""
    log = write_small_mcap(tmp_path / "log.mcap", {"origin_lat": "36.0", "origin_lon": "-75.0"},
                           extra=HOSTILE[name])
    check(worker, Case("hostile mcap", name, ["ingest", log, "-o", tmp_path / "out"], tmp_path,
                       output=tmp_path / "out"))
