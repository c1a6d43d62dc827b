"""Seeded byte mutations of the CSV files of data_samples/sci_mission against the contract.

One file of the folder is mutated per case.  When ingest succeeds, every
row that survived whole (with the header) must be in its stream; a refusal
must be one clean line.
"""

import shutil
from functools import cache
from pathlib import Path

import pytest
from fuzzkit import profile
from fuzzkit.contract import Case, check
from fuzzkit.csvfile import CsvLayout, layout
from fuzzkit.mutate import mutate
from fuzzkit.samples import SCI, stream_times

STREAM_OF_FILE = {"nav.csv": "nav", "adcp.csv": "flow", "fluorometer.csv": "chem",
                  "behavior.csv": "behavior"}
CASES = [(name, seed) for seed in profile.seeds("csv") for name in STREAM_OF_FILE]


@cache
def _original(name: str) -> bytes:
    return (SCI / name).read_bytes()


@cache
def _layout(name: str) -> CsvLayout:
    return layout(_original(name))


@pytest.mark.parametrize(("name", "seed"), CASES)
def test_csv_mutation(name, seed, worker, baseline, tmp_path):
    """One mutated CSV file in a copy of the sci mission: intact rows kept, or exit 2."""
    folder = tmp_path / "sci_mission"
    shutil.copytree(SCI, folder)
    mutation = mutate(_original(name), seed)
    (folder / name).write_bytes(mutation.apply(_original(name)))
    stream = STREAM_OF_FILE[name]
    expected = _layout(name).intact_times(mutation) & stream_times(baseline(SCI))[stream]

    def keeps_intact(out: Path) -> None:
        missing = expected - stream_times(out).get(stream, set())
        assert not missing, f"{stream}: {len(missing)} intact rows of {name} lost"

    check(worker, Case(f"csv-mutation {name}", str(mutation),
                       ["ingest", folder, "-o", tmp_path / "out"], tmp_path,
                       output=tmp_path / "out", expect=keeps_intact))
