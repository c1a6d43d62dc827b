"""Windows of a CSV folder being appended: once a whole snapshot is pinned, a snapshot
ingests each file's header and its rows from the checkpoint on, and the rows it gives
are the whole folder's; a window that could read otherwise (a column whose type the
rows of the window alone infer differently, a file added, ``mission.toml`` grown, a row
out of time order) takes the whole folder instead.  The folders are written by hand,
so what each file holds is known without the reader."""

from pathlib import Path

import numpy as np
import pytest

from cptlogs.dataset import STREAMS
from cptlogs.ingest import ingest
from cptlogs.watch.live import IngestOptions, LiveInputs, Settled
from tests.cptlogs.watch.cases import check_case

T0_S = 1_767_225_600
"""The first row's time (Unix seconds: 2026-01-01T00:00:00Z)."""
NS = 1_000_000_000
READ_TO_S = 19
"""The latest row the settled steps read, of every stream (s after :data:`T0_S`): at
most the fixture's last."""
MISSION = 'mission_id = "hand"\norigin_lat = 36.0\norigin_lon = -75.0\nthreshold = 0.5\n'


def _rows(kind: str, seconds: range, integers: bool = False) -> str:
    """The rows of one file at whole ``seconds`` after :data:`T0_S`: each value a
    function of its second, written as a decimal (``integers``: as whole numbers)."""
    lines = []
    for s in seconds:
        values = {"nav": (s * 1.5, s * -0.5), "adcp": (0.25, 0.125), "fluorometer": (s % 7 / 7,)}
        cells = [f"{round(v)}" if integers else f"{v + 0.001:.3f}" for v in values[kind]]
        lines.append(",".join([str(T0_S + s), *cells]))
    return "".join(line + "\n" for line in lines)


HEADERS = {"nav": "time,x,y\n", "adcp": "time,east,north\n", "fluorometer": "time,value\n"}


def _append(folder: Path, kind: str, text: str) -> None:
    with open(folder / f"{kind}.csv", "a") as f:
        f.write(text)


def _grow(folder: Path, seconds: range, **kinds: bool) -> None:
    """Append the rows of ``seconds`` to every file (``kinds``: which as whole numbers)."""
    for kind in HEADERS:
        _append(folder, kind, _rows(kind, seconds, kinds.get(kind, False)))


@pytest.fixture
def live(tmp_path):
    """A folder of 20 s of rows followed by a :class:`LiveInputs`, its first (whole)
    snapshot taken."""
    folder = tmp_path / "mission"
    folder.mkdir()
    (folder / "mission.toml").write_text(MISSION)
    for kind, header in HEADERS.items():
        (folder / f"{kind}.csv").write_text(header)
    _grow(folder, range(20))
    with LiveInputs([folder], IngestOptions()) as inputs:
        inputs.poll()
        first = inputs.snapshot()
        assert first.result is not None and not first.window
        inputs.first = first
        inputs.folder_path = folder
        yield inputs


def _settled(inputs: LiveInputs, first_needed_s: int, read_to_s: int = READ_TO_S) -> Settled:
    """The past settled up to ``first_needed_s`` (s after :data:`T0_S`), its steps having
    read every stream to ``read_to_s``."""
    return Settled((T0_S + first_needed_s) * NS, inputs.first.result.mission.meta,
                   dict.fromkeys(STREAMS, (T0_S + read_to_s) * NS))


def _next(inputs: LiveInputs, first_needed_s: int, read_to_s: int = READ_TO_S):
    """Poll, and snapshot with the past settled up to ``first_needed_s``."""
    inputs.poll()
    return inputs.snapshot(_settled(inputs, first_needed_s, read_to_s))


def test_appended_rows_are_read_from_the_checkpoint_as_the_whole_folder_reads_them(live):
    _grow(live.folder_path, range(20, 30))
    snapshot = _next(live, 25)
    assert snapshot.window and live.whole_ingests == 1
    window = live.windows.paths[0]
    assert (window / "nav.csv").read_text() == HEADERS["nav"] + _rows("nav", range(20, 30))
    assert (window / "mission.toml").read_text() == MISSION
    whole = live.whole()
    for stream in ("nav", "flow", "chem"):
        got = snapshot.result.mission.arrow(stream).to_pandas()
        assert len(got) == 10 and got.equals(_rows_from(whole, stream, got["time"].iloc[0]))
    assert snapshot.result.mission.meta.t0_ns == T0_S * NS


def test_a_file_that_gained_no_row_is_left_out_of_the_window(live):
    for kind in ("nav", "fluorometer"):
        _append(live.folder_path, kind, _rows(kind, range(20, 30)))
    _next(live, 25)  # no flow row after the checkpoint: the window lacks flow
    assert live.whole_ingests == 2
    _append(live.folder_path, "adcp", _rows("adcp", range(20, 30)))
    _grow(live.folder_path, range(30, 40))
    assert _next(live, 35).window and live.whole_ingests == 2


def _integers(folder: Path) -> None:
    """Rows whose nav values are whole numbers: alone they read as int64, in the whole
    file as float64."""
    _grow(folder, range(20, 30), nav=True)


def _added(folder: Path) -> None:
    """A behaviour log that appears with rows from the mission's start."""
    (folder / "behavior.csv").write_text(f"time,mode\n{T0_S},find\n{T0_S + 21},track_in\n")
    _grow(folder, range(20, 30))


def _metadata(folder: Path) -> None:
    """``mission.toml`` gains a key."""
    with open(folder / "mission.toml", "a") as f:
        f.write("full_scale = 5.0\n")
    _grow(folder, range(20, 30))


def _late(folder: Path) -> None:
    """A fluorometer row from before the checkpoint, written after it."""
    _grow(folder, range(20, 30))
    _append(folder, "fluorometer", _rows("fluorometer", range(5, 6)))


def _late_alone(folder: Path) -> None:
    """The fluorometer's only new row is from before the checkpoint (in order by itself)."""
    for kind in ("nav", "adcp"):
        _append(folder, kind, _rows(kind, range(20, 30)))
    _append(folder, "fluorometer", _rows("fluorometer", range(5, 6)))


@pytest.mark.parametrize("change", [_integers, _added, _metadata, _late, _late_alone])
def test_what_a_window_cannot_tell_takes_the_whole_folder(live, change):
    change(live.folder_path)
    snapshot = _next(live, 25)
    assert not snapshot.window and snapshot.result is not None
    assert live.whole_ingests == 2


def _rows_from(mission, stream: str, first_ns: int):
    table = mission.arrow(stream).to_pandas()
    return table[table["time"] >= first_ns].reset_index(drop=True)


def test_each_file_starts_at_the_latest_checkpoint_early_enough_for_it(live):
    """nav ahead of the other files at a checkpoint: its window starts at an earlier one."""
    _append(live.folder_path, "nav", _rows("nav", range(20, 40)))
    for kind in ("adcp", "fluorometer"):
        _append(live.folder_path, kind, _rows(kind, range(20, 30)))
    assert _next(live, 25).window  # a checkpoint: nav to 39 s, the others to 29 s
    _append(live.folder_path, "nav", _rows("nav", range(40, 50)))
    for kind in ("adcp", "fluorometer"):
        _append(live.folder_path, kind, _rows(kind, range(30, 50)))
    snapshot = _next(live, 35)
    assert snapshot.window and live.whole_ingests == 1
    window = live.windows.paths[0]
    assert (window / "nav.csv").read_text() == HEADERS["nav"] + _rows("nav", range(20, 50))
    assert (window / "adcp.csv").read_text() == HEADERS["adcp"] + _rows("adcp", range(30, 50))
    whole = live.whole()
    for stream in ("nav", "flow", "chem"):
        got = snapshot.result.mission.arrow(stream).to_pandas()
        assert got.equals(_rows_from(whole, stream, got["time"].iloc[0])), stream


def test_a_file_whose_rows_at_every_checkpoint_reach_past_the_first_needed_is_read_whole(live):
    _grow(live.folder_path, range(20, 30))
    snapshot = _next(live, 10)  # the only checkpoint's rows reach 19 s
    assert snapshot.window
    window = live.windows.paths[0]
    assert (window / "nav.csv").read_text() == HEADERS["nav"] + _rows("nav", range(30))
    np.testing.assert_allclose(snapshot.result.mission.column("nav", "x_m"),
                               np.arange(30) * 1.5 + 0.001, rtol=0, atol=1e-9)


def test_a_simulated_csv_folder_written_in_many_pieces_is_read_by_windows(simulated, tmp_path):
    """The events and the ``-o`` dataset are ``declare``'s and ``ingest``'s on the finished
    folder, and past the first polls the snapshots read windows."""
    watched = check_case([simulated["csv"]], tmp_path, 3, 40)
    assert watched.whole_ingests <= 8 and watched.snapshots >= 30


def _same_rows_as_the_folder(snapshot, folder: Path) -> None:
    """The snapshot's rows of every stream are an ingest of the real ``folder``'s, from
    the snapshot's first row on (its rows end where the folder's complete rows do)."""
    whole = ingest([folder], None).mission
    for stream in ("nav", "flow", "chem"):
        got = snapshot.result.mission.arrow(stream).to_pandas()
        assert got.equals(_rows_from(whole, stream, got["time"].iloc[0])), stream


def test_a_half_written_row_is_held_back_until_its_newline(live, tmp_path):
    _grow(live.folder_path, range(20, 30))
    row = _rows("nav", range(30, 31))
    _append(live.folder_path, "nav", row[:9])
    snapshot = _next(live, 25)
    assert snapshot.window
    window = live.windows.paths[0]
    assert (window / "nav.csv").read_text() == HEADERS["nav"] + _rows("nav", range(20, 30))
    _append(live.folder_path, "nav", row[9:])
    for kind in ("adcp", "fluorometer"):
        _append(live.folder_path, kind, _rows(kind, range(30, 31)))
    _grow(live.folder_path, range(31, 40))
    snapshot = _next(live, 35)
    assert snapshot.window and live.whole_ingests == 1
    assert (window / "nav.csv").read_text() == HEADERS["nav"] + _rows("nav", range(30, 40))
    _same_rows_as_the_folder(snapshot, live.folder_path)


def test_non_finite_cells_read_as_the_whole_folder_reads_them(live):
    """A chem value of nan or inf (a chem row then means nothing), a nav x of inf (null,
    y kept), a flow east of nan: the window gives the rows the whole folder gives."""
    _grow(live.folder_path, range(20, 30))
    _append(live.folder_path, "fluorometer", f"{T0_S + 30},nan\n{T0_S + 31},inf\n")
    _append(live.folder_path, "nav", f"{T0_S + 30},inf,1.5\n{T0_S + 31},-inf,1.5\n")
    _append(live.folder_path, "adcp", f"{T0_S + 30},nan,0.5\n{T0_S + 31},0.25,0.5\n")
    _grow(live.folder_path, range(32, 40))
    snapshot = _next(live, 25)
    assert snapshot.window and live.whole_ingests == 1
    _same_rows_as_the_folder(snapshot, live.folder_path)
    assert len(snapshot.result.mission.arrow("chem")) == 18  # 20..39 s but 30 and 31 s


def _truncated(folder: Path) -> None:
    """nav.csv cut back to its rows before 10 s (a logger starting its file again)."""
    with open(folder / "nav.csv", "r+") as f:
        f.truncate(len(HEADERS["nav"] + _rows("nav", range(10))))
    for kind in ("adcp", "fluorometer"):
        _append(folder, kind, _rows(kind, range(20, 30)))


def _cut_and_regrown(folder: Path) -> None:
    """nav.csv cut back to its rows before 10 s and written again past its length, with
    other values, between two polls."""
    with open(folder / "nav.csv", "r+") as f:
        f.truncate(len(HEADERS["nav"] + _rows("nav", range(10))))
    _append(folder, "nav", _rows("nav", range(10, 30), integers=True))
    for kind in ("adcp", "fluorometer"):
        _append(folder, kind, _rows(kind, range(20, 30)))


def _header_rewritten(folder: Path) -> None:
    """nav.csv's header rewritten in place (x and y swapped: the same length), then
    rows appended."""
    with open(folder / "nav.csv", "r+") as f:
        f.write("time,y,x\n")
    _grow(folder, range(20, 30))


def _replaced(folder: Path) -> None:
    """nav.csv replaced by a new file (x and y swapped), with rows to 29 s."""
    (folder / "new.csv.tmp").write_text("time,y,x\n" + _rows("nav", range(30)))
    (folder / "new.csv.tmp").replace(folder / "nav.csv")
    for kind in ("adcp", "fluorometer"):
        _append(folder, kind, _rows(kind, range(20, 30)))


@pytest.mark.parametrize("change", [_truncated, _cut_and_regrown, _header_rewritten,
                                    _replaced])
def test_a_file_read_again_takes_the_whole_folder_then_windows_again(live, change):
    change(live.folder_path)
    snapshot = _next(live, 25)
    assert not snapshot.window and live.whole_ingests == 2
    _same_rows_as_the_folder(snapshot, live.folder_path)
    nav = (live.folder_path / "nav.csv").read_text().splitlines()
    _append(live.folder_path, "nav", _rows("nav", range(int(nav[-1].split(",")[0]) - T0_S + 1,
                                                       40)))
    for kind in ("adcp", "fluorometer"):
        _append(live.folder_path, kind, _rows(kind, range(30, 40)))
    snapshot = _next(live, 35, read_to_s=9)  # truncated, nav held rows to 9 s
    assert snapshot.window and live.whole_ingests == 2
    _same_rows_as_the_folder(snapshot, live.folder_path)


def _behind(folder: Path) -> None:
    """A fluorometer row earlier than the fluorometer's last one read."""
    _append(folder, "fluorometer", _rows("fluorometer", range(18, 19)))


def _again(folder: Path) -> None:
    """A second fluorometer row at the time of its last one, which the settled steps
    read (in order in its file, but it may change what they read)."""
    _append(folder, "fluorometer", _rows("fluorometer", range(READ_TO_S, READ_TO_S + 1)))


def _unreadable(folder: Path) -> None:
    """A nav row whose time does not read."""
    _append(folder, "nav", "soon,1.0,2.0\n")


def _grown_metadata(folder: Path) -> None:
    with open(folder / "mission.toml", "a") as f:
        f.write("full_scale = 5.0\n")
    _append(folder, "nav", _rows("nav", range(20, 21)))


def test_the_rows_a_folder_gained_are_told_by_their_times_and_streams(live):
    _append(live.folder_path, "fluorometer", _rows("fluorometer", range(20, 22)))
    _append(live.folder_path, "nav", _rows("nav", range(20, 21)))
    live.poll()
    assert sorted(live.news(_settled(live, 10))) == [((T0_S + 20) * NS, frozenset({"nav"})),
                                                     ((T0_S + 20) * NS, frozenset({"chem"})),
                                                     ((T0_S + 21) * NS, frozenset({"chem"}))]


@pytest.mark.parametrize("change", [_behind, _again, _unreadable, _grown_metadata, _added])
def test_rows_gained_that_may_read_otherwise_are_not_told(live, change):
    change(live.folder_path)
    live.poll()
    assert live.news(_settled(live, 10)) is None
