"""Seeded byte mutations of real Nortek AD2CP files against the ingest contract.

The files (``fuzzkit.samples.AD2CP_FILES``) are the small ones, among them the
dual-profile Sig1000_dp_echo; the two over 1 MB are left to the contract test.

Besides the contract (a valid dataset or one error line, no traceback, no
stray file such as DOLfYN's ``.index`` beside the input), every flow row and
every ``flow_profile`` time must be the time of a burst or average record
whose checksums still pass in the mutated file (damaged records are dropped,
and nothing DOLfYN makes up for a missing ping is kept).
"""

from functools import cache

import pytest
from fuzzkit import profile
from fuzzkit.ad2cpfile import profile_times
from fuzzkit.contract import Case, check
from fuzzkit.mutate import mutate
from fuzzkit.samples import AD2CP_FILES, ADCP, flow_times, stream_times

pytest.importorskip("mhkit", reason="AD2CP fuzzing needs the adcp extra")

CASES = [(name, seed) for seed in profile.seeds("ad2cp") for name in AD2CP_FILES]


@cache
def _original(name: str) -> bytes:
    return (ADCP / name).read_bytes()


@pytest.mark.parametrize(("name", "seed"), CASES)
def test_ad2cp_mutation(name, seed, worker, tmp_path):
    """One mutated copy of an AD2CP file: rows only from intact records, or exit 2."""
    mutation = mutate(_original(name), seed)
    path = tmp_path / name
    path.write_bytes(mutation.apply(_original(name)))
    intact = profile_times(path.read_bytes())

    def from_intact_records(out):
        rows = set(flow_times(out).tolist())
        assert rows <= intact, f"{len(rows - intact)} flow rows from no intact record"
        cells = stream_times(out).get("flow_profile", set())
        assert cells <= intact, f"{len(cells - intact)} profile times from no intact record"

    check(worker, Case(f"ad2cp-mutation {name}", str(mutation),
                       ["ingest", path, "-o", tmp_path / "out"], tmp_path,
                       output=tmp_path / "out", expect=from_intact_records))


def test_walk_finds_the_burst_and_average_records():
    """The independent walk counts what docs/ingest.md says each file holds."""
    assert [len(profile_times(_original(n))) for n in AD2CP_FILES] == [59, 61, 150, 100, 3, 116]
