"""The heart of watch: logs written in chunks cut anywhere give, live, exactly what
``declare`` gives on the finished files, and at the end the dataset ``ingest`` writes.

Each case appends finished logs (the samples of data_samples/, a simulated mission
exported as alog, MCAP and CSV, an unchunked MCAP) to their files in random pieces
(:mod:`chunks`, seeded generators) and polls the watch's loop after every piece, with a
fake clock: no sleeping, no timing.  An alog beside a real PD0 file: test_pd0window.py."""

import os
import shutil
from pathlib import Path

import mcap.reader
import mcap.writer
import numpy as np
import pytest

from cptlogs import Mission
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.watch.live import IngestOptions
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.cases import (
    DECLARATION_KEYS,
    SIM_OPTIONS,
    FakeClock,
    assert_declare_equal,
    assert_same_dataset,
    check_case,
    watch_in_chunks,
)
from tests.cptlogs.watch.chunks import sources, write_in_chunks

ROOT = Path(__file__).parents[3]
DUCK = ROOT / "data_samples" / "duck_mission.mcap"
SCI = ROOT / "data_samples" / "sci_mission"


def test_the_duck_mcap_written_in_chunks(tmp_path):
    events = check_case([DUCK], tmp_path, seed=1, chunks=10).events
    assert any(e.kind == "lcdp" for e in events[:-10])  # reported before the end


def test_the_sci_csv_folder_appended_in_chunks(tmp_path):
    check_case([SCI], tmp_path, seed=2, chunks=10)


def _unchunked(source: Path, target: Path) -> Path:
    """``source`` rewritten without chunks, its metadata after the messages."""
    with open(source, "rb") as f:
        reader = mcap.reader.make_reader(f)
        messages = list(reader.iter_messages())
        metadata = list(reader.iter_metadata())
    with open(target, "wb") as out:
        writer = mcap.writer.Writer(out, use_chunking=False)
        writer.start()
        schemas, channels = {}, {}
        for schema, channel, message in messages:
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                            schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id])
            writer.add_message(channels[channel.id], message.log_time, message.data,
                               message.publish_time, message.sequence)
        for record in metadata:
            writer.add_metadata(record.name, record.metadata)
        writer.finish()
    return target


def test_an_unchunked_mcap_written_in_chunks(tmp_path):
    log = _unchunked(DUCK, tmp_path / "unchunked.mcap")
    check_case([log], tmp_path, seed=3, chunks=12)


@pytest.mark.parametrize("fmt", ["alog", "mcap", "csv"])
def test_a_simulated_mission_exported_and_written_in_chunks(simulated, tmp_path, fmt):
    events = check_case([simulated[fmt]], tmp_path, seed=4, chunks=10,
                        options=SIM_OPTIONS[fmt]).events
    if fmt == "alog":  # no metadata to wait for: nothing is ever revised
        assert not any(e.kind == "revised" for e in events)


def test_the_events_do_not_depend_on_the_chunks(simulated, tmp_path):
    options = IngestOptions(profile="moos-nav", origin="36.1833,-75.75")
    runs = [watch_in_chunks([simulated["alog"]], tmp_path / str(seed), seed, chunks, options)
            for seed, chunks in ((5, 9), (6, 15), (7, 1))]
    reported = [r.reported for r in runs]
    contacts = sum(e.kind == "hit" for e in reported[0])  # each ends in one LCDP
    assert contacts - sum(e.kind == "lcdp" for e in reported[0]) in (0, 1)
    assert any(e.kind == "behavior" for e in reported[0])
    assert reported[0] == reported[1] == reported[2]
    live = [[e for e in r.events if e.kind not in ("end", "behavior")] for r in runs]
    assert live[0] == live[1] == live[2]  # the very same lines, in the same order


def test_a_replaced_log_is_said_and_followed_to_the_same_end(tmp_path):
    live = tmp_path / "live" / "sci"
    shutil.copytree(SCI, live)
    events = []
    with Watch([live], events.append, params=WatchParams(), clock=FakeClock()) as watch:
        watch.step()
        first = [e for e in events if e.kind == "lcdp"]
        nav = live / "nav.csv"
        text = nav.read_bytes()
        nav.write_bytes(text[:len(text) // 2])  # truncated in place: a logger restarted
        watch.step()
        (live / "rewritten.tmp").write_bytes(text)
        os.replace(live / "rewritten.tmp", nav)  # then replaced by the whole file
        watch.step()
        watch.finish("test")
        reported = watch.reported["declarer"]
    restarts = [e.text for e in events if e.kind == "restart"]
    assert restarts == [f"{nav}: truncated to {len(text) // 2} bytes (after {len(text)} read); "
                        "reading it again from the start",
                        f"{nav}: replaced by a new file; reading it again from the start"]
    assert any(e.kind == "revised" for e in events)  # what rested on the lost half
    assert first and [e for e in reported if e.kind == "lcdp"] == first
    assert_declare_equal(reported, ingest(live, None).mission)


def test_max_lag_stops_waiting_for_a_silent_stream_and_says_which(tmp_path):
    live = tmp_path / "live" / "sci"
    live.mkdir(parents=True)
    for name in ("nav.csv", "fluorometer.csv", "mission.toml"):
        shutil.copy(SCI / name, live / name)
    lines = (SCI / "adcp.csv").read_bytes().splitlines(keepends=True)
    (live / "adcp.csv").write_bytes(b"".join(lines[:11]))  # 10 samples, then silence
    for max_lag, expected in ((None, "still waiting for flow"), (30.0, "stopped waiting for flow")):
        events = []
        with Watch([live], events.append, params=WatchParams(max_lag_s=max_lag),
                   clock=FakeClock()) as watch:
            watch.step()
        lags = [e.text for e in events if e.kind == "lag"]
        assert len(lags) == 1 and lags[0].startswith(f"{expected}: no sample after "), lags
        lcdps = [e for e in events if e.kind == "lcdp"]
        if max_lag is None:
            assert lcdps == []  # every LCDP is after the flow's last sample
        else:
            assert len(lcdps) > 3  # declared on the flow held from its last sample


def test_ctrl_c_ends_the_watch_with_the_dataset(tmp_path):
    live = tmp_path / "live" / "duck.mcap"
    live.parent.mkdir()
    shutil.copy(DUCK, live)
    events, naps = [], []

    def sleep(seconds):
        naps.append(seconds)
        if len(naps) == 3:
            raise KeyboardInterrupt

    with Watch([live], events.append, output=tmp_path / "m", clock=FakeClock()) as watch:
        result = watch.run(sleep=sleep)
    assert naps == [0.25, 0.25, 0.25]  # the default poll (docs/watch.md)
    assert events[-1].kind == "end" and events[-1].doc["reason"] == "interrupted"
    assert result.path == tmp_path / "m" and Mission.open(tmp_path / "m").streams


def test_idle_ends_the_watch_on_the_clock_it_is_given(tmp_path):
    live = tmp_path / "duck.mcap"
    shutil.copy(DUCK, live)
    events = []
    with Watch([live], events.append, params=WatchParams(idle_s=3.0),
               clock=FakeClock()) as watch:
        watch.run(sleep=lambda s: None)  # the fake clock advances 1 s a poll
    assert events[-1].doc["reason"] == "no growth for 3 s"


def test_a_method_without_online_step_is_refused():
    from dataclasses import replace

    from cptlogs.errors import WatchError
    from cptlogs.replay.methods import get_method
    from cptlogs.watch.replay import check_online

    offline = replace(get_method("siz_m"), online_kernel="")
    with pytest.raises(WatchError, match="method siz_m has no online step"):
        check_online(offline)


@pytest.mark.parametrize("offset", [1000, 516_633 + 1 + 7])  # in chunk 1's data; chunk 2's length
def test_a_damaged_mcap_being_written_ends_as_ingest_reads_it(tmp_path, offset):
    damaged = bytearray(DUCK.read_bytes())
    damaged[offset] ^= 0x40
    log = tmp_path / "damaged.mcap"
    log.write_bytes(bytes(damaged))
    watched = watch_in_chunks([log], tmp_path, seed=9, chunks=8)
    events, reported = watched.events, watched.reported
    reference = ingest(watched.targets, tmp_path / "ingested")
    assert_same_dataset(tmp_path / "watched", tmp_path / "ingested")
    assert not all(p.complete for p in reference.mission.meta.provenance)
    result = declare(reference.mission)
    evaluations = [e.doc for e in reported if e.kind == "evaluation"]
    assert [d["t_eval"] for d in evaluations] == result.lcdps["t_eval_s"].tolist()
    assert [d["declared"] for d in evaluations] == result.lcdps["declared"].tolist()
    end = events[-1].doc
    assert {k: end[k] for k in DECLARATION_KEYS} == {
        k: result.to_json()[k] for k in DECLARATION_KEYS}


def test_an_input_that_stops_growing_while_another_grows_is_reported(tmp_path):
    a, b = tmp_path / "a.alog", tmp_path / "b.alog"
    a.write_text("%% LOGSTART 1767225600.0\n")
    b.write_text("%% LOGSTART 1767225600.0\n")
    events = []
    with Watch([a, b], events.append, params=WatchParams(silent_s=3.0),
               clock=FakeClock()) as watch:
        watch.step()  # both read at t = 2 s
        for i in range(3):  # a grows at t = 3, 4, 5 s; b stays
            with open(a, "a") as f:
                f.write(f"{i}.0 NAV_X pNav 1\n")
            watch.step()
        with open(b, "a") as f:
            f.write("0.0 NAV_Y pNav 1\n")
        watch.step()
    silent = [e.text for e in events if e.kind == "silent"]
    assert silent == [f"{b}: no new data for 3 s while another log grows",
                      f"{b}: growing again"]


def test_a_writer_killed_in_the_middle_of_a_line(simulated, tmp_path):
    """The alog ends inside a line: watch never reads it, and the end is ingest's (which
    ignores that line and says so)."""
    whole = simulated["alog"].read_bytes()
    cut = tmp_path / "cut.alog"
    cut.write_bytes(whole[:whole.rindex(b"\n", 0, len(whole) - 1) + 9])
    options = IngestOptions(profile="moos-nav", origin="36.1833,-75.75")
    events = check_case([cut], tmp_path, seed=10, chunks=6, options=options).events
    assert not any(e.kind == "revised" for e in events)
    reference = ingest(tmp_path / "live" / "cut.alog", None, **options.kwargs())
    assert not reference.mission.meta.provenance[0].complete


def test_strict_refuses_a_damaged_log_at_the_end_only(tmp_path):
    from cptlogs.errors import IngestError

    damaged = bytearray(DUCK.read_bytes())
    damaged[1000] ^= 0x40  # in chunk 1's data: its CRC no longer matches
    log = tmp_path / "live" / "damaged.mcap"
    log.parent.mkdir()
    events = []
    with Watch([log], events.append, ingest_options=IngestOptions(strict=True),
               clock=FakeClock()) as watch:
        write_in_chunks([(DUCK, log)], np.random.default_rng(11), 4, watch.step)
        log.write_bytes(bytes(damaged))  # the same length: its first bytes unchanged
        watch.step()
        assert any(e.kind == "lcdp" for e in events)  # declared live on the intact file
        with pytest.raises(IngestError, match="damaged or cut short, and strict reading"):
            watch.finish("test")


class RecordingSink:
    """A live view that keeps what it is shown."""

    settled_only = rows_only = False

    def __init__(self) -> None:
        self.shown, self.closed = [], 0

    def update(self, live, horizon_ns, now):
        self.shown.append((len(live.evaluations), horizon_ns, now))

    def close(self):
        self.closed += 1


def test_live_views_see_each_declared_snapshot_then_the_finished_files(tmp_path):
    live = tmp_path / "live" / DUCK.name
    pairs = sources(DUCK, live)
    sink, events = RecordingSink(), []
    with Watch([live], events.append, sinks=[sink], clock=FakeClock()) as watch:
        write_in_chunks(pairs, np.random.default_rng(3), 12, watch.step)
        watch.finish("test")
    horizons = [h for _, h, _ in sink.shown]
    assert horizons[-1] is None and len(horizons) >= 2
    assert horizons[:-1] == sorted(horizons[:-1])
    assert sink.shown[-1][0] == len(declare(ingest([live], None).mission).lcdps) > 3
    assert [now for _, _, now in sink.shown] == sorted(now for _, _, now in sink.shown)
    assert sink.closed == 1
