"""Seeded byte mutations of data_samples/duck_mission.mcap against the ingest contract.

Every message whose chunk survives whole (and whose channel is still
declared somewhere) must reach the dataset; anything lost must be marked
``complete: false``; intact ``cpt`` metadata must give the intact file's
mission metadata.
"""

import json
from functools import cache
from pathlib import Path

import pytest
from fuzzkit import profile
from fuzzkit.contract import Case, check
from fuzzkit.mcapfile import McapLayout, layout
from fuzzkit.mutate import Mutation, Piece, mutate
from fuzzkit.samples import DUCK, stream_times

STREAM_OF_TOPIC = {"/nav": "nav", "/adcp": "flow", "/fluorometer": "chem", "/behavior": "behavior"}
META_KEYS = ("mission_id", "origin", "chem", "source")


@cache
def _original() -> bytes:
    return DUCK.read_bytes()


@cache
def _layout() -> McapLayout:
    return layout(_original())


def _expect(mutation: Mutation, base: Path):
    """The dataset checks of one mutated file, against the intact file's dataset ``base``."""
    lay = _layout()
    base_times = stream_times(base)
    base_meta = json.loads((base / "mission.json").read_text())
    intact = lay.intact_times(mutation)

    def check_dataset(out: Path) -> None:
        times = stream_times(out)
        for topic, stream in STREAM_OF_TOPIC.items():
            missing = (intact.get(topic, set()) & base_times[stream]) - times.get(stream, set())
            assert not missing, f"{stream}: {len(missing)} messages of intact chunks lost"
        meta = json.loads((out / "mission.json").read_text())
        complete = all(p["complete"] for p in meta["provenance"])
        lost = [s for s, t in base_times.items() if len(t & times.get(s, set())) < len(t)]
        assert not (lost and complete), f"{lost} lost rows but provenance says complete"
        if lay.metadata_intact(mutation):
            changed = [k for k in META_KEYS if meta.get(k) != base_meta.get(k)]
            assert not changed, f"cpt metadata intact but {changed} differ"
        elif meta["mission_id"] != base_meta["mission_id"]:
            assert not complete, "cpt metadata dropped with provenance complete"

    return check_dataset, sum(len(v) for v in intact.values())


@pytest.mark.parametrize("seed", profile.seeds("mcap"))
def test_mcap_mutation(seed, worker, baseline, tmp_path):
    """One mutated duck mission: a valid dataset keeping the intact chunks, or exit 2."""
    mutation = mutate(_original(), seed)
    path = tmp_path / "duck_mission.mcap"
    path.write_bytes(mutation.apply(_original()))
    expect, intact = _expect(mutation, baseline(DUCK))
    usable = _layout().header_intact(mutation) and intact
    check(worker, Case(
        "mcap-mutation", str(mutation), ["ingest", path, "-o", tmp_path / "out"], tmp_path,
        output=tmp_path / "out", expect=expect,
        must_succeed=f"{intact} messages lie in intact chunks" if usable else None))


def test_layout_counts_the_statistics_total():
    """The independent walk finds the 25,692 messages the file's Statistics record counts."""
    whole = Mutation(0, "none", (Piece(0, len(_original())),))
    counts = {t: len(v) for t, v in _layout().intact_times(whole).items()}
    assert counts == {"/nav": 3846, "/adcp": 223, "/fluorometer": 21531, "/behavior": 92}
