"""Seeded byte mutations of the three real RDI PD0 files against the ingest contract.

Every ensemble whose bytes survive whole (its checksum still passes) and
that the intact file's ingest kept must still become a flow row, and every
flow row must come from an ensemble of the mutated file whose checksum
passes (damaged ensembles are dropped); exit 2 is accepted only when fewer
than two intact kept ensembles are left (DOLfYN decodes files of two or more,
a documented limit: docs/ingest.md).
"""

from functools import cache
from pathlib import Path

import numpy as np
import pytest
from fuzzkit import profile
from fuzzkit.contract import Case, check
from fuzzkit.mutate import Mutation, mutate
from fuzzkit.pd0file import Ensemble, ensembles, intact_kept, kept_clocks
from fuzzkit.samples import ADCP, PD0_FILES, flow_times

pytest.importorskip("mhkit", reason="PD0 fuzzing needs the adcp extra")

MIN_ENSEMBLES = 2
"""The fewest intact ensembles a PD0 file must keep to be ingested."""
CASES = [(name, seed) for seed in profile.seeds("pd0") for name in PD0_FILES]


@cache
def _original(name: str) -> bytes:
    return (ADCP / name).read_bytes()


@cache
def _ensembles(name: str) -> tuple[Ensemble, ...]:
    return tuple(ensembles(_original(name)))


def _expected(name: str, mutation: Mutation, base: Path) -> int:
    found = list(_ensembles(name))
    return intact_kept(found, kept_clocks(found, flow_times(base)), mutation)


@pytest.mark.parametrize(("name", "seed"), CASES)
def test_pd0_mutation(name, seed, worker, baseline, tmp_path):
    """One mutated copy of a PD0 file: the intact kept ensembles as flow rows, or exit 2."""
    mutation = mutate(_original(name), seed)
    path = tmp_path / name
    path.write_bytes(mutation.apply(_original(name)))
    expected = _expected(name, mutation, baseline(ADCP / name))
    valid = ensembles(path.read_bytes())

    def keeps_intact(out: Path) -> None:
        times = flow_times(out) if (out / "flow.parquet").exists() else np.array([], np.int64)
        assert len(times) >= expected, f"{len(times)} flow rows, {expected} intact kept ensembles"
        sourced = len(kept_clocks(valid, times))
        assert sourced == len(set(times.tolist())), (
            f"{len(times) - sourced} flow rows from ensembles that fail their checksum")

    check(worker, Case(
        f"pd0-mutation {name}", str(mutation), ["ingest", path, "-o", tmp_path / "out"],
        tmp_path, output=tmp_path / "out", expect=keeps_intact,
        must_succeed=f"{expected} intact ensembles give flow" if expected >= MIN_ENSEMBLES
        else None))


def test_walk_finds_the_documented_ensembles(baseline):
    """The independent walk agrees with docs/ingest.md: 22, 1721 and 262 complete ensembles."""
    assert [len(_ensembles(n)) for n in PD0_FILES] == [22, 1721, 262]
    kept = kept_clocks(list(_ensembles("RDI_withBT.000")),
                       flow_times(baseline(ADCP / "RDI_withBT.000")))
    assert len(kept) == 901
