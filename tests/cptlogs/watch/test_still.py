"""A poll whose new lines cannot move the horizon ingests nothing, and reports nothing
less: the lag gate's :meth:`~cptlogs.watch.gate.LagGate.still` checked against the
horizon it then gives, and a watch that skips such polls checked poll by poll against
one that ingests at every poll, with and without a live view that shows only what
is settled (the Foxglove view)."""

import shutil

import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission
from cptlogs.watch.foxglove import FoxgloveSink, ServeAddress
from cptlogs.watch.gate import REQUIRED_STREAMS, LagGate
from cptlogs.watch.live import IngestOptions
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.cases import SIM_ORIGIN, FakeClock
from tests.cptlogs.watch.chunks import sources, write_in_chunks

T0 = pd.Timestamp("2026-01-01T00:00:00Z")
COLUMNS = {"nav": {"x_m": 0.0, "y_m": 0.0}, "flow": {"east_mps": 1.0, "north_mps": 0.0},
           "chem": {"value": 0.0}}


def _mission(times_s: dict[str, list[float]]) -> Mission:
    tables = {s: pd.DataFrame({"time": [T0 + pd.Timedelta(seconds=t) for t in ts],
                               **{c: [v] * len(ts) for c, v in COLUMNS[s].items()}})
              for s, ts in times_s.items()}
    return Mission.build("still", **tables)


def _ns(seconds: float) -> int:
    return T0.value + round(seconds * 1e9)


@pytest.mark.parametrize("max_lag_s", [None, 8.0])
def test_records_the_gate_calls_still_leave_its_horizon_and_notices(max_lag_s):
    """Random streams' ends and random records appended after them: whenever ``still``
    says yes, the horizon of the extended mission is the same and no notice comes; it
    says no once every stream holding the horizon has a record, and yes when one of them
    has none and the records neither feed a stream behind nor put one behind."""
    rng = np.random.default_rng(11)
    said = {True: 0, False: 0}
    for _ in range(40):
        ends = {s: float(rng.integers(30, 42)) for s in REQUIRED_STREAMS}
        times = {s: [0.0, end] for s, end in ends.items()}
        gate = LagGate(max_lag_s)
        horizon, _ = gate.horizon(_mission(times))
        records = []
        for _ in range(int(rng.integers(1, 4))):
            stream = str(rng.choice(REQUIRED_STREAMS))
            t_s = times[stream][-1] + float(rng.integers(0, 7))
            times[stream].append(t_s)
            records.append((_ns(t_s), frozenset({stream})))
        still = gate.still(records)
        said[still] += 1
        after = LagGate(max_lag_s, set(gate.behind))
        if still:
            assert after.horizon(_mission(times)) == (horizon, [])
        holding = {s for s in REQUIRED_STREAMS if _ns(ends[s]) == horizon
                   and (max_lag_s is None or s not in gate.behind)}
        fed = {s for _, streams in records for s in streams}
        if holding <= {s for s in fed if times[s][-1] > ends[s]}:
            assert not still
        slowest = min(ends[s] for s in REQUIRED_STREAMS if s not in gate.behind)
        limit = 60.0 if max_lag_s is None else max_lag_s
        if not holding <= fed and not fed & gate.behind and all(
                times[s][-1] - slowest <= limit for s in fed):
            assert still
    assert said[True] > 5 and said[False] > 5


def test_a_record_of_the_behaviour_log_or_an_unknown_horizon_is_never_still():
    gate = LagGate()
    assert not gate.still([(_ns(1), frozenset({"chem"}))])  # no horizon yet
    gate.horizon(_mission({"nav": [0, 20], "flow": [0, 10], "chem": [0, 20]}))
    assert gate.still([(_ns(21), frozenset({"chem"}))])
    assert gate.still([(_ns(11), frozenset({"chem"})), (_ns(11), frozenset({"nav"}))])
    assert not gate.still([(_ns(11), frozenset({"flow"}))])  # flow held the horizon
    assert not gate.still([(_ns(21), frozenset({"behavior"}))])
    assert not gate.still([(_ns(71), frozenset({"chem"}))])  # flow would fall 60 s behind


ALOG_OPTIONS = IngestOptions(profile="moos-nav", origin=SIM_ORIGIN)


class EveryPoll(Watch):
    """A watch that ingests at every poll where a copy grew."""

    def _still(self) -> bool:
        return False


def _polls(kind, log, tmp_path, seed, params, sinks=(), look=None, options=ALOG_OPTIONS):
    """The events of each poll of a watch of ``log`` (a file or a folder) written in 60
    pieces (with ``look``: each poll's events, then what ``look()`` gives after it), and
    how many polls ingested."""
    polls, ingested = [[]], []
    target = tmp_path / f"{kind.__name__}{len(sinks)}" / log.name
    with kind(target, polls[-1].append, ingest_options=options, params=params,
              clock=FakeClock(), sinks=sinks) as watch:
        snapshot = watch.live.snapshot

        def counted(*args):
            ingested.append(1)
            return snapshot(*args)

        watch.live.snapshot = counted

        def step():
            watch.emit = polls[-1].append
            watch.step()
            if look is not None:
                polls[-1].append(look())
            polls.append([])

        write_in_chunks(sources(log, target), np.random.default_rng(seed), 60, step)
    return polls, len(ingested)


def _first_25_s(simulated, tmp_path, flow_until_s):
    """The first 25 s of the simulated alog (with ``flow_until_s``: no flow after it)."""
    lines = simulated["alog"].read_bytes().splitlines(keepends=True)
    kept = [line for line in lines if line.startswith(b"%") or (
        float(line.split()[0]) <= 25.0 and not (
            flow_until_s is not None and line.split()[1].startswith(b"CURRENT_")
            and float(line.split()[0]) > flow_until_s))]
    log = tmp_path / "first25.alog"
    log.write_bytes(b"".join(kept))
    return log


@pytest.mark.parametrize("flow_until_s", [None, 12.0])
def test_skipping_still_polls_reports_the_same_at_every_poll(simulated, tmp_path, flow_until_s):
    """The first 25 s of a simulated alog (an LCDP and its evaluation; with
    ``flow_until_s``, no flow after it and ``max_lag_s`` 5 s) written in pieces of
    about 0.4 s of log: every poll reports exactly what a watch ingesting at every poll
    reports, and fewer polls ingest."""
    log = _first_25_s(simulated, tmp_path, flow_until_s)
    params = WatchParams(verbose=True, max_lag_s=None if flow_until_s is None else 5.0)
    skipping, n_skipping = _polls(Watch, log, tmp_path, 3, params)
    every, n_every = _polls(EveryPoll, log, tmp_path, 3, params)
    assert skipping == every
    kinds = {e.kind for poll in every for e in poll}
    assert {"lcdp", "evaluation", "hit"} <= kinds
    assert ("lag" in kinds) is (flow_until_s is not None)
    assert n_skipping < 0.8 * n_every


class Shown:
    """A live view that keeps nothing (what it shows is looked at elsewhere)."""

    def __init__(self, settled_only: bool) -> None:
        self.settled_only, self.rows_only = settled_only, False

    def update(self, live, horizon_ns, now) -> None:
        pass

    def close(self) -> None:
        pass


@pytest.mark.parametrize("flow_until_s", [None, 12.0])
def test_a_foxglove_view_shows_at_every_poll_what_it_shows_when_every_poll_ingests(
        simulated, tmp_path, flow_until_s):
    """The live Foxglove view publishes nothing past the horizon, so a watch whose only
    view it is skips the polls that cannot move it: after every poll each topic has
    published exactly the messages it has beside a watch ingesting at every poll, and
    fewer polls ingest."""
    log = _first_25_s(simulated, tmp_path, flow_until_s)
    params = WatchParams(verbose=True, max_lag_s=None if flow_until_s is None else 5.0)
    shown = {}
    for kind in (Watch, EveryPoll):
        sink = FoxgloveSink(ServeAddress("127.0.0.1", 0))
        shown[kind] = _polls(kind, log, tmp_path, 4, params, [sink],
                             lambda sink=sink: {t: list(m) for t, m in sink.published.items()})
    (skipping, n_skipping), (every, n_every) = shown[Watch], shown[EveryPoll]
    assert skipping == every
    assert n_skipping < 0.8 * n_every
    assert every[-2][-1]["/siz"] and every[-2][-1]["/map/lcdps"]  # evaluations were drawn


def test_one_view_that_shows_past_the_horizon_takes_every_poll(simulated, tmp_path):
    """Beside views that show only what is settled, one that shows more (``--html``)
    makes every poll that read something ingest."""
    log = _first_25_s(simulated, tmp_path, None)
    params = WatchParams(verbose=True)
    n_every = _polls(EveryPoll, log, tmp_path, 4, params)[1]
    assert _polls(Watch, log, tmp_path, 4, params, [Shown(True)])[1] < 0.8 * n_every
    assert _polls(Watch, log, tmp_path, 4, params, [Shown(True), Shown(False)])[1] == n_every


def test_skipping_still_polls_over_a_csv_folder_reports_the_same_at_every_poll(simulated,
                                                                               tmp_path):
    """The simulated CSV folder's first 25 s written in pieces: every poll reports what a
    watch ingesting at every poll reports, and fewer polls ingest."""
    folder = tmp_path / "first25"
    shutil.copytree(simulated["csv"], folder)
    for file in folder.glob("*.csv"):
        lines = file.read_text().splitlines(keepends=True)
        start = pd.Timestamp(lines[1].split(",")[0])
        file.write_text(lines[0] + "".join(
            line for line in lines[1:] if pd.Timestamp(line.split(",")[0]) - start
            <= pd.Timedelta(seconds=25)))
    params = WatchParams(verbose=True)
    skipping, n_skipping = _polls(Watch, folder, tmp_path, 3, params, options=IngestOptions())
    every, n_every = _polls(EveryPoll, folder, tmp_path, 3, params, options=IngestOptions())
    assert skipping == every
    assert {"lcdp", "evaluation", "hit"} <= {e.kind for poll in every for e in poll}
    assert n_skipping < 0.9 * n_every  # the files grow in random turns


def test_skipping_still_polls_over_an_mcap_being_recorded_reports_the_same_at_every_poll(
        simulated, tmp_path):
    """The simulated MCAP's first 25 s, unchunked with its metadata first, written in
    pieces: every poll reports what a watch ingesting at every poll reports, and fewer
    polls ingest."""
    import mcap.reader
    import mcap.writer

    log = tmp_path / "first25.mcap"
    with open(simulated["mcap"], "rb") as f, open(log, "wb") as out:
        reader = mcap.reader.make_reader(f)
        messages = list(reader.iter_messages())
        writer = mcap.writer.Writer(out, use_chunking=False)
        writer.start()
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        schema = writer.register_schema("cptlogs.json", "jsonschema", b"{}")
        ids = {topic: writer.register_channel(topic, "json", schema)
               for topic in dict.fromkeys(c.topic for _, c, _ in messages)}
        start = messages[0][2].log_time
        for _, channel, message in messages:
            if message.log_time - start <= 25 * 10**9:
                writer.add_message(ids[channel.topic], message.log_time, message.data,
                                   message.publish_time)
    params = WatchParams(verbose=True)
    skipping, n_skipping = _polls(Watch, log, tmp_path, 3, params, options=IngestOptions())
    every, n_every = _polls(EveryPoll, log, tmp_path, 3, params, options=IngestOptions())
    assert skipping == every
    assert {"lcdp", "evaluation", "hit"} <= {e.kind for poll in every for e in poll}
    assert n_skipping < 0.8 * n_every


HEADER = b"%% LOGSTART 1767225600.000\n"


def _cycle(t_s: float, app: bytes = b"pNav") -> bytes:
    return (f"{t_s:.3f} NAV_X ".encode() + app + b" 1.0\n" + f"{t_s:.3f} NAV_Y ".encode() + app
            + f" 2.0\n{t_s:.3f} CURRENT_E iADCP 0.5\n{t_s:.3f} CURRENT_N iADCP 0.0\n"
              f"{t_s:.3f} FLUOR_V iFluor 0.0\n".encode())


@pytest.mark.parametrize(("gained", "expected"), [
    (b"10.010 FLUOR_V iFluor 0.1\n10.020 DEPLOY pHelm true\n10.100 NAV_X pNav 1.5\n",
     [(10.01, {"chem"}), (10.1, {"nav"})]),  # DEPLOY is read by no stream
    (b"9.500 FLUOR_V iFluor 0.1\n", None),  # before the last line read and the horizon
    (b"10.500 NAV_X pNav 1.5\n10.300 FLUOR_V iFluor 0.1\n",  # late, but after the horizon
     [(10.5, {"nav"}), (10.3, {"chem"})]),
    (b"10.500 NAV_X pNav 1.5\n10.000 FLUOR_V iFluor 0.1\n", None),  # late, at the horizon
    (b"10.500 NAV_X pNav 1.5\n5.000 DEPLOY pHelm true\n", [(10.5, {"nav"})]),  # read by none
    (b"10.010 NAV_X uSimMarine 1.5\n", None),  # not the app the snapshot took NAV_X from
    (b"10.010 FLUOR_V\n", None),  # not TIME VARIABLE SOURCE
    (b"ten FLUOR_V iFluor 0.1\n", None),
    (b"nan FLUOR_V iFluor 0.1\n", None),
])
def test_the_lines_a_copy_gained_are_told_by_the_streams_they_feed(tmp_path, gained, expected):
    _check_news(tmp_path, b"", gained, expected)


AHEAD = b"10.500 NAV_X pNav 1.2\n10.500 NAV_Y pNav 2.0\n"
"""Nav half a second past the horizon (10 s): the far side of the steps' nav there."""


@pytest.mark.parametrize(("gained", "expected"), [
    (b"10.200 NAV_X pNav 1.1\n", None),  # between the horizon and the nav after it
    (b"10.500 NAV_X pNav 1.1\n", None),  # at the nav after the horizon
    (b"10.700 FLUOR_V iFluor 0.1\n10.600 NAV_X pNav 1.3\n",
     [(10.7, {"chem"}), (10.6, {"nav"})]),
    (b"10.200 FLUOR_V iFluor 0.1\n", [(10.2, {"chem"})]),  # late for nav, not for chem
])
def test_a_line_written_late_is_told_only_past_what_the_steps_read(tmp_path, gained,
                                                                   expected):
    _check_news(tmp_path, AHEAD, gained, expected)


def _check_news(tmp_path, ahead: bytes, gained: bytes, expected) -> None:
    log = tmp_path / "live.alog"
    log.write_bytes(HEADER + b"".join(_cycle(t) for t in range(11)) + ahead)
    options = IngestOptions(profile="moos-nav", origin=SIM_ORIGIN)
    with Watch(log, [].append, ingest_options=options, clock=FakeClock()) as watch:
        watch.step()
        with open(log, "ab") as f:
            f.write(gained)
        watch.live.poll()
        news = watch.live.news(watch.settled)
    if expected is None:
        assert news is None
    else:
        assert news == [(_ns(t), frozenset(s)) for t, s in expected]
