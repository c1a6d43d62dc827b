"""Windows: once the past is settled, a poll over an alog ingests only the end of the
copies and carries the declarer on, and anything the end alone cannot tell (a line out
of time order, a variable from a second app, a file read again) takes the whole copies
again; the events stay ``declare``'s on the finished file either way."""

import gzip
import os
from pathlib import Path

import numpy as np
import pytest

from cptlogs.ingest import ingest
from cptlogs.watch.live import IngestOptions
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.cases import (
    FakeClock,
    assert_declare_equal,
    assert_no_data_revised,
    assert_same_dataset,
)
from tests.cptlogs.watch.chunks import write_in_chunks

ALOG = IngestOptions(profile="moos-nav", origin="36.1833,-75.75")


class Polls:
    """Poll ``watch`` and note, per poll, whether it ingested the whole copies."""

    def __init__(self, watch: Watch) -> None:
        self.watch, self.whole = watch, []

    def __call__(self) -> None:
        before = self.watch.live.whole_ingests
        self.watch.step()
        self.whole.append(self.watch.live.whole_ingests > before)


def _line_time(line: bytes) -> float:
    return float(line.split()[0])


def follow(source: Path, tmp_path: Path, disrupt=None, chunks: int = 16):
    """Write ``source`` to ``tmp_path/live`` in ``chunks`` pieces, ``disrupt(live, polls)``
    half-way; the events, the polls and the live file."""
    data = source.read_bytes()
    half = data.index(b"\n", len(data) // 2) + 1
    live = tmp_path / "live" / source.name
    parts = [tmp_path / "first", tmp_path / "rest"]
    parts[0].write_bytes(data[:half])
    parts[1].write_bytes(data[half:])
    events = []
    rng = np.random.default_rng(12)
    with Watch([live], events.append, output=tmp_path / "watched", ingest_options=ALOG,
               params=WatchParams(verbose=True), clock=FakeClock()) as watch:
        polls = Polls(watch)
        write_in_chunks([(parts[0], live)], rng, chunks // 2, polls)
        if disrupt is not None:
            disrupt(live, polls)
        write_in_chunks([(parts[1], live)], rng, chunks // 2, polls)
        watch.finish("test")
        reported = [*watch.reported["declarer"], *watch.reported["behaviour"]]
        window = watch.live.windows.paths[0]
        assert window.stat().st_size < live.stat().st_size / 4  # the last window: the end
    reference = ingest(live, tmp_path / "ingested", **ALOG.kwargs())
    assert_same_dataset(tmp_path / "watched", tmp_path / "ingested")
    assert_declare_equal(reported, reference.mission)
    return events, polls, live


def test_a_long_alog_written_in_many_pieces_is_read_by_windows(simulated, tmp_path):
    events, polls, _ = follow(simulated["alog"], tmp_path, chunks=30)
    assert_no_data_revised(events)
    assert not any(e.kind == "revised" for e in events)
    assert sum(polls.whole) <= 5 < len(polls.whole) - sum(polls.whole)


def _jostled(source: Path, target: Path, delay_s: float) -> Path:
    """``source`` with its lines in the order a logger receives them when each arrives
    up to ``delay_s`` after its time (drawn per line): a little out of time order."""
    data = source.read_bytes()
    end = data.index(b"\n", data.rindex(b"\n%%") + 1) + 1 if b"\n%%" in data else 0
    lines = data[end:].splitlines(keepends=True)
    arrival = [_line_time(line) for line in lines] + np.random.default_rng(14).uniform(
        0.0, delay_s, len(lines))
    target.write_bytes(data[:end] + b"".join(lines[i] for i in np.argsort(arrival,
                                                                          kind="stable")))
    return target


def test_an_alog_a_little_out_of_time_order_is_read_by_windows(simulated, tmp_path):
    """Lines up to 50 ms late (a logger's mail from several apps) change nothing settled:
    the polls read windows, with ``declare``'s events and ``ingest``'s dataset."""
    source = _jostled(simulated["alog"], tmp_path / "jostled.alog", 0.05)
    times = [_line_time(line) for line in source.read_bytes().splitlines()
             if line[:1].isdigit()]
    assert np.sum(np.diff(times) < 0) > 1000  # out of order throughout
    events, polls, _ = follow(source, tmp_path, chunks=30)
    assert not any(e.kind == "revised" for e in events)
    assert sum(polls.whole) <= 6 < len(polls.whole) - sum(polls.whole)


def _append(live: Path, text: str) -> None:
    with open(live, "a") as f:
        f.write(text)


def _late_hit(live: Path, polls: Polls) -> None:
    """A fluorometer line from the mission's first second, written late: a hit (a new
    contact, and an LCDP) the settled past now holds."""
    _append(live, "0.500 FLUOR_V iFluorometer 5.0\n")
    polls()


def _second_app(live: Path, polls: Polls) -> None:
    """NAV_X from a second app: which app the alog reader takes depends on the whole file."""
    last = live.read_bytes().rstrip(b"\n").rsplit(b"\n", 1)[-1]
    _append(live, f"{_line_time(last):.3f} NAV_X pNavAlt 0.0\n")
    polls()


def _replaced(live: Path, polls: Polls) -> None:
    """The log replaced by a new file with the same lines (a logger's restart)."""
    new = live.with_suffix(".tmp")
    new.write_bytes(live.read_bytes())
    os.replace(new, live)
    polls()


@pytest.mark.parametrize("disrupt", [_late_hit, _second_app, _replaced])
def test_what_a_window_cannot_tell_takes_the_whole_copies(simulated, tmp_path, disrupt):
    n = []
    events, polls, _ = follow(simulated["alog"], tmp_path,
                              lambda live, p: (n.append(len(p.whole)), disrupt(live, p)))
    before, at, after = polls.whole[:n[0]], polls.whole[n[0]], polls.whole[n[0] + 1:]
    assert not all(before) and at
    if disrupt is _second_app:  # from then on the app is chosen from the whole file
        assert all(after)
    else:
        assert not all(after)
    if disrupt is _late_hit:
        assert any(e.kind == "revised" for e in events)


def test_a_gzip_alog_is_ingested_whole_at_every_poll(simulated, tmp_path):
    """A gzip stream cannot be read from the middle: no window, the same events."""
    source = tmp_path / "sim16.alog.gz"
    source.write_bytes(gzip.compress(simulated["alog"].read_bytes(), mtime=0))
    live = tmp_path / "live" / source.name
    with Watch([live], lambda event: None, ingest_options=ALOG, clock=FakeClock()) as watch:
        polls = Polls(watch)
        write_in_chunks([(source, live)], np.random.default_rng(13), 8, polls)
        watch.finish("test")
        reported = watch.reported["declarer"]
    assert len(polls.whole) > 3 and all(polls.whole[1:])  # the first may see no whole record
    assert_declare_equal(reported, ingest(live, None, **ALOG.kwargs()).mission)
