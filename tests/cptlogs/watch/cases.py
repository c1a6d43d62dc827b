"""What every chunked-writing case of watch checks, shared by its tests.

:func:`watch_in_chunks` writes finished logs to their places in random pieces
(:mod:`chunks`) while polling a :class:`~cptlogs.watch.session.Watch` driven by a
:class:`FakeClock`; :func:`check_case` then compares the watch with ``ingest`` and
``declare`` on the finished files: the events (:func:`assert_declare_equal`) and the
``-o`` dataset byte for byte (:func:`assert_same_dataset`)."""

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cptlogs import Mission
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.watch.live import IngestOptions
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.chunks import sources, write_in_chunks

DECLARATION_KEYS = ("declared", "t_s", "time_utc", "x_m", "y_m", "lat", "lon", "n_lcdps_seen",
                    "error_m", "method", "params", "mission")
"""The fields of a declaration event compared with ``declare --json``'s."""

PLAIN = IngestOptions()
"""No profile, no origin: what ``ingest LOG`` does."""

SIM_ORIGIN = "36.1833,-75.75"
"""The origin of the simulated missions' local frame (the alog records none)."""
FORMATS = ("alog", "mcap", "csv")
"""The formats ``sim run --export`` writes a simulated mission in, by short name."""
SIM_WRITERS = {"alog": ("alog", ".alog"), "mcap": ("mcap-log", ".mcap"), "csv": ("csv-log", "")}
"""Each format's raw-log writer (``cptlogs.export.registry``) and file suffix."""
SIM_OPTIONS = {"alog": IngestOptions(profile="moos-nav", origin=SIM_ORIGIN),
               "mcap": PLAIN, "csv": PLAIN}
"""How ``ingest`` reads each format back (an alog with its profile and origin)."""


class FakeClock:
    """A clock that advances one second per reading, and ``advance(s)`` more on demand."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        self.now += 1.0
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += seconds


def pausing(watch: Watch, clock: FakeClock, rng: np.random.Generator,
            mean_pause_s: float) -> Callable[[], None]:
    """A step for :func:`write_in_chunks`: a random pause of the writer (the clock moves
    on, exponential with mean ``mean_pause_s``), during which the watch polls one to
    three times (the first sees the new piece, the others nothing new)."""

    def step() -> None:
        polls = int(rng.integers(1, 4))
        for _ in range(polls):
            clock.advance(float(rng.exponential(mean_pause_s)) / polls)
            watch.step()

    return step


@dataclass(frozen=True)
class Watched:
    """What a watch of logs written in chunks gave: every event it emitted (``live``:
    how many before the writing ended), its final reported events, the paths written,
    where the pieces ended (:func:`write_in_chunks`), and how many snapshots it took
    while they were written, and of those how many ingested the whole copies."""

    events: list
    live: int
    reported: list
    targets: list[Path]
    cuts: list[tuple[Path, int]]
    snapshots: int = 0
    whole_ingests: int = 0


def watch_in_chunks(logs: list[Path], tmp: Path, seed: int, chunks: int,
                    options: IngestOptions = PLAIN, mean_pause_s: float | None = None) -> Watched:
    """Write ``logs`` under ``tmp/live`` in chunks, polling a watch after each (with
    ``mean_pause_s``, through :func:`pausing`), then end it."""
    targets = [tmp / "live" / log.name for log in logs]
    pairs = [pair for log, target in zip(logs, targets, strict=True)
             for pair in sources(log, target)]
    events: list = []
    rng, clock = np.random.default_rng(seed), FakeClock()
    with Watch(targets, events.append, output=tmp / "watched", ingest_options=options,
               params=WatchParams(verbose=True), clock=clock) as watch:
        step = watch.step if mean_pause_s is None else pausing(watch, clock, rng, mean_pause_s)
        cuts = write_in_chunks(pairs, rng, chunks, step)
        live, snapshots, whole = len(events), watch.live.snapshots, watch.live.whole_ingests
        watch.finish("test")
        return Watched(events, live, [*watch.reported["declarer"], *watch.reported["behaviour"]],
                       targets, cuts, snapshots, whole)


def simulated_log(folder: Path, seed: int, fmt: str, t_max_s: float) -> tuple[Path, Any]:
    """The simulated mission of ``seed`` exported as ``fmt`` in ``folder``, as ``cptlogs
    sim run --seed SEED --t-max T --origin SIM_ORIGIN --export FMT PATH`` writes it
    (the same functions), and the simulator's result (the vehicle's own declaration)."""
    from cptlogs.export import write_log
    from cptlogs.sim.mission import to_mission
    from cptlogs.sim.params import SimParams
    from cptlogs.sim.run import run

    writer, suffix = SIM_WRITERS[fmt]
    result = run(SimParams(t_max_s=t_max_s), seed)
    mission = to_mission(result, mission_id=f"sim{seed}", origin=SIM_ORIGIN)
    return write_log(mission, writer, folder / f"sim{seed}{suffix}"), result


def _nan(value):
    return math.nan if value is None else value


def assert_declare_equal(reported: Iterable[Any], mission: Mission,
                         must_declare: bool = True) -> Any:
    """The reported LCDPs, evaluations and declaration (events with ``kind`` and
    ``doc``) are ``declare``'s on ``mission``, with every LCDP; ``must_declare``: and
    ``declare`` declares.  Returns ``declare``'s result."""
    reported = list(reported)
    result = declare(mission)
    table = result.lcdps
    lcdps = [e.doc for e in reported if e.kind == "lcdp"]
    evaluations = [e.doc for e in reported if e.kind == "evaluation"]
    assert len(lcdps) == len(evaluations) == len(table) > 3
    assert [d["lcdp"] for d in lcdps] == list(range(1, len(table) + 1))
    for name in ("t_last_s", "x_m", "y_m", "t_eval_s"):
        assert [d[name] for d in lcdps] == table[name].tolist(), name
    assert [d["t_eval"] for d in evaluations] == table["t_eval_s"].tolist()
    for name in ("est_x_m", "est_y_m", "r_m", "xf_min_m", "xf_max_m", "yf_min_m", "yf_max_m"):
        np.testing.assert_array_equal([_nan(d[name]) for d in evaluations], table[name],
                                      err_msg=name)
    assert [d["declared"] for d in evaluations] == table["declared"].tolist()
    declarations = [e.doc for e in reported if e.kind == "declaration"]
    assert result.declared or not must_declare
    assert len(declarations) == int(result.declared)
    if result.declared:
        expected = result.to_json()
        assert {k: declarations[0][k] for k in DECLARATION_KEYS} == {
            k: expected[k] for k in DECLARATION_KEYS}
    return result


TEXT_SUFFIXES = (".alog", ".csv")
"""The logs made of lines."""


def assert_cut_inside_lines(cuts: list[tuple[Path, int]]) -> None:
    """Of the pieces written to text logs, one at least ended inside a line (the watch
    saw a line cut in the middle)."""
    text = [(path, end) for path, end in cuts if path.suffix in TEXT_SUFFIXES]
    ends = [path.read_bytes()[end - 1:end] for path, end in text
            if end < path.stat().st_size]
    assert not ends or any(byte != b"\n" for byte in ends)


def assert_same_dataset(watched: Path, ingested: Path) -> None:
    """The two mission directories hold the same files, byte for byte."""
    names = sorted(p.name for p in ingested.iterdir())
    assert sorted(p.name for p in watched.iterdir()) == names
    for name in names:
        assert (watched / name).read_bytes() == (ingested / name).read_bytes(), name


def assert_no_data_revised(events) -> None:
    """Revisions only ever come from the log's metadata arriving, never from data read
    before it was complete."""
    for event in events:
        if event.kind == "revised":
            assert event.doc["reason"].startswith("the mission's "), event.text


def check_case(logs, tmp_path, seed, chunks, options=PLAIN, revisable=False,
               must_declare=True, mean_pause_s=None) -> Watched:
    """Watch ``logs`` written in chunks and compare it with ``ingest`` and ``declare`` on
    the finished files; ``revisable``: a log whose reader makes earlier rows from later
    ones."""
    watched = watch_in_chunks(logs, tmp_path, seed, chunks, options, mean_pause_s)
    assert_cut_inside_lines(watched.cuts)
    reference = ingest(watched.targets, tmp_path / "ingested", **options.kwargs())
    assert_same_dataset(tmp_path / "watched", tmp_path / "ingested")
    result = assert_declare_equal(watched.reported, reference.mission, must_declare)
    if not revisable:
        assert_no_data_revised(watched.events)
    end = watched.events[-1]
    assert end.kind == "end" and end.doc["declared"] is result.declared
    return watched
