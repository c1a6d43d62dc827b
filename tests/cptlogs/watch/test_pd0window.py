"""A PD0 file written beside an alog is read by windows: three real recordings (the flow
referenced by GPS velocities from GGA positions, which take the next fix, the clock
correction given; VMDAS's speed made good, the clock from a fix per ensemble; bottom
track without GPS), each with an alog of nav and chem on its clock, written in pieces
cut anywhere.  Every other window's rows from the first one still needed on are those
of an ingest of the whole copies; the events end as ``declare``'s on the finished files
and the dataset as ``ingest``'s, and with the clock given nothing is revised.  A poll
whose fixes move the clock correction (the median over all fixes) takes the whole
copies, and so does one without three fixes before the first row needed
(hand-built)."""

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from cptlogs import Mission
from cptlogs.export.alogwrite import write_alog
from cptlogs.ingest import ingest
from cptlogs.ingest.pd0 import read_ensembles
from cptlogs.ingest.pd0scan import read_layout
from cptlogs.ingest.profile import FlowSpec, Profile, as_profile
from cptlogs.ingest.source import RecordOrder
from cptlogs.watch.live import IngestOptions
from cptlogs.watch.pd0window import Pd0Clock
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.cases import (
    FakeClock,
    assert_declare_equal,
    assert_no_data_revised,
    assert_same_dataset,
)
from tests.cptlogs.watch.chunks import write_in_chunks
from tests.cptlogs.watch.test_mcapwindow import CheckedPolls

ADCP = Path(__file__).parents[3] / "tests" / "data" / "adcp"
OPTIONS = IngestOptions(profile="moos-nav", origin="44.92,-66.99")
CHUNKS = 14
CASES = {  # file, its ensembles written, the reference, the clock given, windowed polls
    "gga": ("winriver01.PD0", slice(None), "gps", 14425.92, 4),
    "made-good": ("vmdas01_wh.ENX", slice(0, 240), "auto", None, 8),
    "bottom-track": ("RDI_withBT.000", slice(900, 1140), "auto", None, 8),
}
"""The GGA case is given its clock correction (the median of its 34 fixes, which moves
with 29 of them as the file grows): what could revise an event there is a GGA velocity
taking the next fix, which the lag gate holds back."""


def pd0_part(name: str, ensembles: slice, target: Path) -> Path:
    """The real file ``name``'s intact ensembles ``ensembles`` (a PD0 file of its own)."""
    data, layout = read_layout(ADCP / name)
    spans = layout.ensembles[ensembles]
    target.write_bytes(data[spans[0, 0]:spans[-1, 1]].tobytes())
    return target


def vehicle_and_fluorometer(pd0: Path, path: Path) -> Path:
    """Nav at 10 Hz and chem on the PD0's UTC clock as one alog, over its ensembles
    (the flow comes from the PD0); the plume crossed every 37 s."""
    time_ns = read_ensembles(pd0).profile.time_ns
    t = np.arange(0.0, (time_ns[-1] - time_ns[0]) / 1e9, 0.1)
    times = pd.Series(pd.to_datetime(time_ns[0] + np.round(t * 1e9).astype(np.int64), utc=True))
    x = 40.0 - 0.1 * t + 3.0 * np.sin(t / 5.0)
    y = 3.0 * np.cos(t / 5.0)
    hits = (np.abs(y) < 1.0) & ((t % 37.0) < 25.0)
    mission = Mission.build("vehicle", nav=pd.DataFrame({"time": times, "x_m": x, "y_m": y}),
                            chem=pd.DataFrame({"time": times,
                                               "value": np.where(hits, 1.0, 0.05)}))
    return write_alog(mission, path)


@pytest.mark.parametrize("case", CASES)
def test_a_pd0_written_beside_an_alog_is_read_by_windows(tmp_path, case):
    name, ensembles, reference, clock_s, windows = CASES[case]
    profile = as_profile(OPTIONS.profile)
    options = replace(OPTIONS, reference=reference, profile=replace(
        profile, flow=replace(profile.flow, gps_clock_offset_s=clock_s)))
    pd0 = pd0_part(name, ensembles, tmp_path / name)
    alog = vehicle_and_fluorometer(pd0, tmp_path / "vehicle.alog")
    live = [tmp_path / "live" / p.name for p in (alog, pd0)]
    events: list = []
    with Watch(live, events.append, output=tmp_path / "watched", ingest_options=options,
               params=WatchParams(verbose=True), clock=FakeClock()) as watch:
        polls = CheckedPolls(watch, every=2)
        write_in_chunks(list(zip((alog, pd0), live, strict=True)),
                        np.random.default_rng(3), CHUNKS, polls)
        watch.finish("test")
        reported = [*watch.reported["declarer"], *watch.reported["behaviour"]]
    ingested = ingest(live, tmp_path / "ingested", **options.kwargs())
    assert_same_dataset(tmp_path / "watched", tmp_path / "ingested")
    assert_declare_equal(reported, ingested.mission, must_declare=False)
    assert sum(polls.window) >= windows, polls.window
    if clock_s is not None:
        assert_no_data_revised(events)


def _result(fixes_s, nav_s=()):
    """A snapshot's result as :class:`Pd0Clock` reads it: a PD0 input with these fixes
    (ADCP clock time, GPS UTC minus it; s) and nav rows (s)."""
    clock = tuple((int(t * 1e9), int(d * 1e9)) for t, d in fixes_s)
    order = RecordOrder(0, 0, True, 0, True, clock=clock)
    report = SimpleNamespace(format="pd0", order=order,
                             times={"nav": np.array([int(t * 1e9) for t in nav_s])})
    return SimpleNamespace(inputs=[report])


def test_a_window_is_read_with_the_median_of_every_fix_so_far_and_holds_while_it_stays():
    clock = Pd0Clock()
    clock.settled(_result([(1, 1.0), (2, 3.0), (3, 2.0)]), whole=True)
    assert clock.pin(Profile()).flow.gps_clock_offset_s == 2.0
    nav = (1, 2, 3, 4)
    same = _result([(3, 2.0), (4, 2.0)], nav)  # 1, 3, 2, 2 s: the median stays 2 s
    moved = _result([(3, 2.0), (4, 5.0)], nav)  # 1, 3, 2, 5 s: 2.5 s
    assert clock.holds(same, first_needed_ns=int(3.5e9))
    assert not clock.holds(moved, first_needed_ns=int(3.5e9))
    # LEAD_FIXES (3) fixes before the first row needed, unless the window has none
    assert not clock.holds(same, first_needed_ns=int(2.5e9))
    assert clock.holds(_result([(3, 2.0), (4, 2.0)], ()), first_needed_ns=int(2.5e9))
    clock.settled(same, whole=False)
    assert clock.fixes[:, 0].tolist() == [int(t * 1e9) for t in (1, 2, 3, 4)]
    given = Profile(flow=FlowSpec(gps_clock_offset_s=7.0))
    assert clock.pin(given) is given and clock.pinned_ns is None
    assert clock.holds(moved, first_needed_ns=int(3.5e9))  # nothing pinned

