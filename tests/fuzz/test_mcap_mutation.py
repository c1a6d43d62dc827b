"""Seeded byte mutations of data_samples/duck_mission.mcap against the ingest contract.

Every message whose chunk survives whole (and whose channel is still
declared somewhere) must reach the dataset; anything lost must be marked
``complete: false``; intact ``cpt`` metadata must give the intact file's
mission metadata.
"""

import io
import json
from functools import cache
from pathlib import Path

import pytest
from fuzzkit import profile
from fuzzkit.contract import Case, check
from fuzzkit.mcapfile import OP_CHUNK, OP_METADATA, McapLayout, layout
from fuzzkit.mutate import Mutation, Piece, mutate
from fuzzkit.samples import DUCK, stream_times
from mcap.reader import make_reader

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
        meta = json.loads((out / "mission.json").read_text())
        complete = all(p["complete"] for p in meta["provenance"])
        problems = [f"{stream}: {len(missing)} messages of intact chunks lost"
                    for topic, stream in STREAM_OF_TOPIC.items()
                    if (missing := (intact.get(topic, set()) & base_times[stream])
                        - times.get(stream, set()))]
        lost = [s for s, t in base_times.items() if len(t & times.get(s, set())) < len(t)]
        if lost and complete:
            problems.append(f"{lost} lost rows but provenance says complete")
        if lay.metadata_intact(mutation):
            changed = [k for k in META_KEYS if meta.get(k) != base_meta.get(k)]
            problems += [f"cpt metadata intact but {changed} differ"] if changed else []
        elif meta["mission_id"] != base_meta["mission_id"] and complete:
            problems.append("cpt metadata dropped with provenance complete")
        assert not problems, "; ".join(problems)

    return check_dataset, sum(len(v) for v in intact.values())


@pytest.mark.parametrize("seed", profile.seeds("mcap"))
def test_mcap_mutation(seed, worker, baseline, tmp_path):
    """One mutated duck mission: a valid dataset keeping the intact chunks, or exit 2.

    Ingest must succeed when the header and the cpt metadata record survived and
    intact chunks remain; a lost cpt record is refused without an origin (by design).
    """
    mutation = mutate(_original(), seed)
    path = tmp_path / "duck_mission.mcap"
    path.write_bytes(mutation.apply(_original()))
    expect, intact = _expect(mutation, baseline(DUCK))
    usable = _layout().header_intact(mutation) and _layout().metadata_intact(mutation) and intact
    check(worker, Case(
        "mcap-mutation", str(mutation), ["ingest", path, "-o", tmp_path / "out"], tmp_path,
        output=tmp_path / "out", expect=expect,
        must_succeed=f"{intact} messages lie in intact chunks" if usable else None))


def _opcode_flip(name: str) -> Mutation:
    """Bit 7 of the opcode of record ``name``: an unknown opcode, which readers skip."""
    ops = {"chunk": OP_CHUNK, "metadata": OP_METADATA}
    kind, _, nth = name.partition(" ")
    record = [r for r in _layout().records if r.op == ops[kind]][int(nth or 1) - 1]
    data = _original()
    return Mutation(-1, f"opcode of {name} at {record.start} ^ 0x80", (
        Piece(0, record.start), Piece(new=bytes([data[record.start] ^ 0x80])),
        Piece(record.start + 1, len(data))))


@pytest.mark.parametrize("name", ["chunk 1", "chunk 2"])
def test_mcap_opcode_flip(name, worker, baseline, tmp_path):
    """A flipped chunk opcode must not drop data silently."""
    mutation = _opcode_flip(name)
    path = tmp_path / "duck_mission.mcap"
    path.write_bytes(mutation.apply(_original()))
    expect, intact = _expect(mutation, baseline(DUCK))
    check(worker, Case(
        "mcap opcode flips", str(mutation), ["ingest", path, "-o", tmp_path / "out"], tmp_path,
        output=tmp_path / "out", expect=expect,
        must_succeed=f"{intact} messages lie in intact chunks"))


def test_mcap_metadata_opcode_flip(worker, baseline, tmp_path):
    """A lost cpt metadata record must not move the frame to the first fix.

    Without an origin the only right answer is a refusal (docs/ingest.md); with
    the log's own origin given, every intact message is kept.
    """
    mutation = _opcode_flip("metadata")
    path = tmp_path / "duck_mission.mcap"
    path.write_bytes(mutation.apply(_original()))
    base = baseline(DUCK)
    expect, intact = _expect(mutation, base)
    check(worker, Case(
        "mcap opcode flips", str(mutation), ["ingest", path, "-o", tmp_path / "out"], tmp_path,
        output=tmp_path / "out", must_refuse="the origin is lost with the cpt metadata"))
    origin = json.loads((base / "mission.json").read_text())["origin"]
    check(worker, Case(
        "mcap opcode flips", f"{mutation}, origin given",
        ["ingest", path, "-o", tmp_path / "out", "--origin", f"{origin['lat']},{origin['lon']}"],
        tmp_path, output=tmp_path / "out", expect=expect,
        must_succeed=f"{intact} messages lie in intact chunks and the origin is given"))


def test_layout_counts_the_statistics_total():
    """The independent walk finds, per topic, the messages the file's Statistics record
    counts (read by the mcap library)."""
    whole = Mutation(0, "none", (Piece(0, len(_original())),))
    counts = {t: len(v) for t, v in _layout().intact_times(whole).items()}
    summary = make_reader(io.BytesIO(_original())).get_summary()
    stats = summary.statistics
    assert counts == {summary.channels[c].topic: n
                      for c, n in stats.channel_message_counts.items()}
    assert sum(counts.values()) == stats.message_count and set(counts) == set(STREAM_OF_TOPIC)
