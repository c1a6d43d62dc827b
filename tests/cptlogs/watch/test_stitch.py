"""The whole mission so far that the live views get: at every update of a watch over
alogs written in pieces, the mission kept across window snapshots is the mission an
ingest of the whole copies makes (``LiveInputs.whole``, run beside it as the
reference): every table row for row and bit for bit, and every field of its metadata
(``mission.json`` as written, key order included); and it is kept, not ingested, at
most updates.  What the kept mission cannot follow (a malformed line, a line out of
time order) takes that ingest instead, and the views still get its mission.  For views
that draw the rows alone (``rows_only``, the live Foxglove server) the kept mission is
the ingest's tables and metadata without the provenance and ingest record, and follows
a PD0 file too."""

import json
from pathlib import Path

import numpy as np
import pandas as pd

from cptlogs.dataset import Mission
from cptlogs.dataset.schema import PROFILE, STREAMS
from cptlogs.ingest import ingest
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.cases import PLAIN, FakeClock
from tests.cptlogs.watch.chunks import sources, write_in_chunks
from tests.cptlogs.watch.test_mcapwindow import rewritten
from tests.cptlogs.watch.test_pd0window import OPTIONS as PD0_OPTIONS
from tests.cptlogs.watch.test_pd0window import pd0_part, vehicle_and_fluorometer
from tests.cptlogs.watch.test_window import ALOG, _jostled


def assert_same_mission(kept: Mission, whole: Mission) -> None:
    """Every table equal row for row (values, types, order) and the metadata alike."""
    assert kept.streams == whole.streams
    for name in (*STREAMS, PROFILE):
        ours, theirs = (m.flow_profile if name == PROFILE else m.table_or_none(name)
                        for m in (kept, whole))
        if theirs is None:
            assert ours is None, name
        else:
            pd.testing.assert_frame_equal(ours, theirs, check_exact=True, obj=name)
    assert json.dumps(kept.meta.to_json()) == json.dumps(whole.meta.to_json())
    assert kept.meta == whole.meta


class Compare:
    """A live view that checks, at every update over a window, the whole mission it gets
    against an ingest of the whole copies (without its provenance and ingest record
    when ``rows_only``), and notes each update: ``"kept"`` (the mission kept),
    ``"ingested"`` (the kept mission given up: the ingest instead) or ``"whole"`` (a
    replay of a whole snapshot, whose own mission is the whole log)."""

    settled_only = False  # updated at every poll that read something

    def __init__(self, rows_only: bool = False) -> None:
        self.rows_only = rows_only
        self.watch: Watch | None = None
        self.updates: list[str] = []
        self.disrupted_at: int | None = None
        """How many updates came before the disruption (``None``: none)."""

    def update(self, live, horizon_ns, now) -> None:
        if live.whole is None:
            self.updates.append("whole")
            return
        before = self.watch.live.whole_ingests
        self.updates.append("kept" if self.watch.live.kept.pieces else "ingested")
        whole = self.watch.live.whole()
        if self.rows_only:
            whole = whole.with_meta(provenance=(), ingest=None)
        assert_same_mission(live.whole_mission(), whole)
        assert self.watch.live.whole_ingests == before  # whole() is not a snapshot

    def close(self) -> None:
        pass

    def before(self) -> list[str]:
        """The updates before the disruption (all of them without one)."""
        return self.updates[:self.disrupted_at]

    def after(self) -> list[str]:
        """The updates from the disruption's on."""
        return [] if self.disrupted_at is None else self.updates[self.disrupted_at:]


def watch_compared(pairs: list[tuple[Path, Path]], tmp_path: Path, chunks: int, seed: int,
                   disrupt=None, options=ALOG, inputs=None, rows_only=False) -> Compare:
    """Write ``pairs`` (source, live path) in ``chunks`` pieces, polling a watch of
    ``inputs`` (default: the live paths) with a :class:`Compare` view after each;
    ``disrupt(live paths)`` half-way."""
    compare = Compare(rows_only)
    rng = np.random.default_rng(seed)
    targets = inputs or list(dict.fromkeys(target for _, target in pairs))
    with Watch(targets, lambda event: None, ingest_options=options,
               params=WatchParams(verbose=True), clock=FakeClock(), sinks=[compare]) as watch:
        compare.watch = watch
        if disrupt is None:
            write_in_chunks(pairs, rng, chunks, watch.step)
        else:
            halves = _halves(pairs, tmp_path)
            write_in_chunks([(first, target) for first, _, target in halves], rng,
                            chunks // 2, watch.step)
            compare.disrupted_at = len(compare.updates)
            disrupt(targets)
            watch.step()
            write_in_chunks([(rest, target) for _, rest, target in halves], rng,
                            chunks // 2, watch.step)
        watch.finish("test")
    return compare


def _halves(pairs: list[tuple[Path, Path]], tmp_path: Path) -> list[tuple[Path, Path, Path]]:
    """Each source cut after the line that ends past its middle: (first, rest, target)."""
    out = []
    for k, (source, target) in enumerate(pairs):
        data = source.read_bytes()
        half = data.index(b"\n", len(data) // 2) + 1
        first, rest = tmp_path / f"first{k}", tmp_path / f"rest{k}"
        first.write_bytes(data[:half])
        rest.write_bytes(data[half:])
        out.append((first, rest, target))
    return out


def _with_unreadable_values(source: Path, folder: Path, every: int) -> Path:
    """The alog with every ``every``-th fluorometer value not a number: rows read that
    cleaning drops, which the ingest record counts (its rows as read)."""
    out, n = [], 0
    for line in source.read_bytes().splitlines(keepends=True):
        words = line.split()
        if len(words) == 4 and words[1] == b"FLUOR_V":
            n += 1
            if n % every == 0:
                line = b" ".join([*words[:3], b"n/a"]) + b"\n"
        out.append(line)
    path = folder / source.name
    path.write_bytes(b"".join(out))
    return path


def test_the_kept_mission_is_the_whole_ingest_at_every_update(simulated, tmp_path):
    source = _with_unreadable_values(simulated["alog"], tmp_path, every=97)
    compare = watch_compared(sources(source, tmp_path / "live" / source.name), tmp_path,
                             chunks=20, seed=5)
    assert "ingested" not in compare.updates and compare.updates.count("kept") > 8
    reference = ingest(tmp_path / "live" / source.name, None, **ALOG.kwargs()).mission
    chem = reference.meta.ingest.inputs[0].streams["chem"]
    assert chem.rows > reference.meta.streams["chem"].rows  # rows read, some dropped


def _split(source: Path, folder: Path) -> list[Path]:
    """The alog as two logs with its header each: the fluorometer's lines, the rest."""
    lines = source.read_bytes().splitlines(keepends=True)
    body = next(i for i, line in enumerate(lines) if not line.startswith(b"%%"))
    chem = [line for line in lines[body:] if line.split()[1] == b"FLUOR_V"]
    rest = [line for line in lines[body:] if line.split()[1] != b"FLUOR_V"]
    paths = [folder / "vehicle.alog", folder / "fluorometer.alog"]
    for path, part in zip(paths, (rest, chem), strict=True):
        path.write_bytes(b"".join(lines[:body] + part))
    return paths


def test_two_logs_are_kept_input_by_input(simulated, tmp_path):
    """Two alogs (the fluorometer's apart): each input's rows as read are its own."""
    logs = _split(simulated["alog"], tmp_path)
    pairs = [(log, tmp_path / "live" / log.name) for log in logs]
    compare = watch_compared(pairs, tmp_path, chunks=20, seed=6)
    assert "ingested" not in compare.updates and compare.updates.count("kept") > 8


def _append(line: bytes):
    def disrupt(targets: list[Path]) -> None:
        with open(targets[0], "ab") as out:
            out.write(line)
    return disrupt


def test_a_malformed_line_takes_the_whole_ingest_from_then_on(simulated, tmp_path):
    """A malformed line is counted and numbered over the whole file: the views get the
    ingest of the whole copies at every update after it, none before."""
    source = simulated["alog"]
    compare = watch_compared(sources(source, tmp_path / "live" / source.name), tmp_path,
                             chunks=16, seed=7, disrupt=_append(b"not-a-time NAV_X pNav 1\n"))
    assert "ingested" not in compare.before() and compare.before().count("kept") > 3
    assert "kept" not in compare.after() and compare.after().count("ingested") > 3


def test_a_line_out_of_order_starts_the_kept_mission_over(simulated, tmp_path):
    """A fluorometer line from the first second, written late: the snapshot that reads
    it is whole, and the mission is kept again from it."""
    source = simulated["alog"]
    compare = watch_compared(sources(source, tmp_path / "live" / source.name), tmp_path,
                             chunks=16, seed=8,
                             disrupt=_append(b"0.500 FLUOR_V iFluorometer 5.0\n"))
    assert compare.after()[0] == "whole" and compare.after().count("kept") > 5
    assert "ingested" not in compare.updates


def test_lines_a_little_out_of_time_order_are_kept(simulated, tmp_path):
    """Lines up to 50 ms late, as a logger writes the mail of several apps: the windows
    read them, and the kept mission is still the whole ingest's."""
    source = _jostled(simulated["alog"], tmp_path / "jostled.alog", 0.05)
    compare = watch_compared(sources(source, tmp_path / "live" / source.name), tmp_path,
                             chunks=20, seed=9)
    assert "ingested" not in compare.updates and compare.updates.count("kept") > 8


def test_an_mcap_being_recorded_is_kept(simulated, tmp_path):
    """The simulated MCAP rewritten in small chunks, its metadata first, a topic no
    stream reads appearing half-way: the messages read, the topics left unread and the
    note on the missing footer are carried on with the rows."""
    source = rewritten(simulated["mcap"], tmp_path / "log.mcap", unread_topic=True)
    compare = watch_compared(sources(source, tmp_path / "live" / source.name), tmp_path,
                             chunks=20, seed=5, options=PLAIN)
    assert "ingested" not in compare.updates and compare.updates.count("kept") > 8
    reference = ingest(tmp_path / "live" / source.name, None).mission
    assert reference.meta.provenance[0].ignored == ("/camera",)


def test_a_csv_folder_is_kept_file_by_file(simulated, tmp_path):
    """The simulated CSV folder, its files appended in random turns: each file's SHA-256
    and rows are carried on with the rows, a file left out of a window included."""
    folder, live = simulated["csv"], tmp_path / "live" / simulated["csv"].name
    compare = watch_compared(sources(folder, live), tmp_path, chunks=30, seed=5,
                             options=PLAIN, inputs=[live])
    assert "ingested" not in compare.updates and compare.updates.count("kept") > 8


def test_a_pd0_file_beside_an_alog_is_kept_for_views_of_the_rows(tmp_path):
    """240 ensembles of ``RDI_withBT.000`` beside an alog on its clock, both written in
    pieces: the rows a window reads from the PD0 file are carried on for views of the
    rows; for views of the inputs' record too the whole copies are ingested instead
    (the PD0 reader's notes count the whole file)."""
    pd0 = pd0_part("RDI_withBT.000", slice(900, 1140), tmp_path / "bt.000")
    alog = vehicle_and_fluorometer(pd0, tmp_path / "vehicle.alog")
    pairs = [(alog, tmp_path / "live" / alog.name), (pd0, tmp_path / "live" / pd0.name)]
    for rows_only in (True, False):
        compare = watch_compared(pairs, tmp_path / str(rows_only), chunks=14, seed=3,
                                 options=PD0_OPTIONS, rows_only=rows_only)
        kept = compare.updates.count("kept")
        assert kept >= 8 if rows_only else kept == 0, " ".join(compare.updates)
