"""Shared test helpers: small missions and raw MCAP logs built in memory or tmp_path."""

import json
import logging
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from mcap.writer import Writer

from cptlogs import Mission
from cptlogs.dataset import Origin, Source
from cptlogs.geo import LocalFrame
from cptlogs.jit.cache import COMPILE_TIMES, announce_compiling

T0_NS = 1_700_000_000_000_000_000
CLI_MAIN = "from cptlogs.cli.main import main; main()"
"""The command line in a fresh process, as a user runs it (``python -c CLI_MAIN ARGS``)."""


def wait_while_running(proc: subprocess.Popen, done: Callable[[], bool],
                       timeout_s: float = 120.0) -> None:
    """Poll ``done()`` until it holds; fail if ``proc`` ends or ``timeout_s`` passes first
    (a hung or dead process), with what it printed."""
    deadline = time.monotonic() + timeout_s
    while not done():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise AssertionError(proc.communicate())
        time.sleep(0.05)


def ctrl_c_default() -> None:
    """``preexec_fn`` of a process a test sends SIGINT to: SIGINT's default action, which
    Python turns into KeyboardInterrupt (a non-interactive shell starts its background
    jobs, and so whatever they start, with SIGINT ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@contextmanager
def reaped(proc: subprocess.Popen) -> Iterator[subprocess.Popen]:
    """``proc``, killed and reaped at the end if it is still running (a failed test)."""
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


@pytest.fixture(autouse=True)
def _compiling_already_said():
    """The "compiling ... kernels, first run only" lines are said once per process: say
    them (silently) before each test, so a cold numba cache (a fresh clone) changes no
    test's output. Tests of the message clear ``announce_compiling``'s cache themselves."""
    logging.disable(logging.INFO)
    try:
        for group in COMPILE_TIMES:
            announce_compiling(group)
    finally:
        logging.disable(logging.NOTSET)


def utc(t_ns) -> pd.Series:
    """datetime64[ns, UTC] of int ns."""
    return pd.Series(pd.to_datetime(np.asarray(t_ns, dtype=np.int64), unit="ns", utc=True))


ORIGIN = Origin(36.0, -75.0)


def small_mission(n: int = 60, origin: Origin | None = ORIGIN) -> Mission:
    """A 6 s mission at 10 Hz: straight track north-east, constant current, a ramp of chem.

    ``n`` must be a multiple of 60 (the behaviour log alternates every 30 samples).
    """
    t = T0_NS + np.arange(n) * 100_000_000
    x, y = np.arange(n) * 0.5, np.arange(n) * 0.25
    nav = {"time": utc(t), "x_m": x, "y_m": y, "heading_deg": np.full(n, 63.43),
           "speed_mps": np.full(n, 1.1), "depth_m": np.full(n, 4.0)}
    if origin is not None:
        nav["lat"], nav["lon"] = LocalFrame(origin.lat, origin.lon).to_latlon(x, y)
    return Mission.build(
        "m1",
        nav=pd.DataFrame(nav),
        flow=pd.DataFrame({"time": utc(t[::10]), "east_mps": 1.0, "north_mps": -0.1}),
        chem=pd.DataFrame({"time": utc(t), "value": np.linspace(0.0, 1.0, n)}),
        behavior=pd.DataFrame({"time": utc(t[::30]),
                               "mode": ["find", "track_in"] * (len(t[::30]) // 2)}),
        origin=origin,
        source=Source(lat=None, lon=None, x_m=20.0, y_m=0.0),
    )


@pytest.fixture
def mission() -> Mission:
    return small_mission()


def write_json_mcap(path: Path, messages: list[tuple[str, int, dict]],
                    metadata: dict[str, str] | None = None, publish_ns: int = 0,
                    chunked: bool = True, chunk_size: int = 1024 * 1024) -> Path:
    """An MCAP file of JSON ``(topic, log_time_ns, message)`` records."""
    with open(path, "wb") as f:
        writer = Writer(f, use_chunking=chunked, chunk_size=chunk_size)
        writer.start()
        schema = writer.register_schema("obj", "jsonschema", b"{}")
        channels: dict[str, int] = {}
        for topic, t, message in messages:
            if topic not in channels:
                channels[topic] = writer.register_channel(topic, "json", schema)
            writer.add_message(channels[topic], log_time=t, publish_time=t + publish_ns,
                               data=json.dumps(message).encode())
        if metadata:
            writer.add_metadata("cpt", metadata)
        writer.finish()
    return path


@pytest.fixture
def make_mission():
    """The ``small_mission`` factory."""
    return small_mission


@pytest.fixture
def json_mcap():
    """The ``write_json_mcap`` helper."""
    return write_json_mcap


def rewrite_table(mission_dir: Path, stream: str, edit) -> None:
    """Replace one Parquet table of a written mission by ``edit(DataFrame)``, keeping its schema.

    NaN and inf stay floats (not nulls), as a tampered or foreign file may hold them; a
    missing text is null.
    """
    file = mission_dir / f"{stream}.parquet"
    table = pq.read_table(file)
    df = edit(table.to_pandas())

    def column(f: pa.Field) -> pa.Array:
        if f.name == "time":
            return pa.array(df[f.name], type=f.type)
        if pa.types.is_string(f.type):
            return pa.array(df[f.name], type=f.type, from_pandas=True)
        return pa.array(df[f.name].to_numpy(), type=f.type)

    arrays = [column(f) for f in table.schema]
    pq.write_table(pa.Table.from_arrays(arrays, schema=table.schema), file)


def rewrite_meta(mission_dir: Path, edit) -> None:
    """Replace ``mission.json`` of a written mission by ``edit(doc)`` (which changes ``doc``)."""
    file = mission_dir / "mission.json"
    doc = json.loads(file.read_text())
    edit(doc)
    file.write_text(json.dumps(doc))


def _set(df: pd.DataFrame, column: str, rows, value) -> pd.DataFrame:
    df.loc[rows, column] = value
    return df


def _table(stream: str, edit):
    return lambda path: rewrite_table(path, stream, edit)


def _meta(edit):
    return lambda path: rewrite_meta(path, edit)


def _deep(path: Path) -> None:
    (path / "mission.json").write_text("[" * 50_000 + "]" * 50_000)


TAMPERINGS = {
    "nav times reversed": (_table("nav", lambda d: d.assign(time=d["time"].to_numpy()[::-1])),
                           r"nav: times are not in order"),
    "chem rows shuffled": (_table("chem", lambda d: d.sample(frac=1.0, random_state=3)),
                           r"chem: times are not in order"),
    "NaN in chem": (_table("chem", lambda d: _set(d, "value", d.index[::10], np.nan)),
                    r"chem: required column 'value' has 6 null or non-finite values"),
    "inf in every 7th chem": (_table("chem", lambda d: _set(d, "value", d.index[::7], np.inf)),
                              r"chem: required column 'value' has 9 null or non-finite"),
    "-inf in flow": (_table("flow", lambda d: _set(d, "north_mps", 2, -np.inf)),
                     r"flow: required column 'north_mps' has 1 null or non-finite"),
    "flow all NaN": (_table("flow", lambda d: d.assign(east_mps=np.nan, north_mps=np.nan)),
                     r"flow: required column 'east_mps' has 6 null or non-finite"),
    "inf depth": (_table("nav", lambda d: _set(d, "depth_m", 4, np.inf)),
                  r"nav: depth_m has 1 infinite values"),
    "latitude 1000": (_table("nav", lambda d: _set(d, "lat", 5, 1000.0)),
                      r"nav: lat/lon outside \[-90, 90\]"),
    "times in 1853": (_table("nav", lambda d: d.assign(time=d["time"] - pd.Timedelta(days=62000))),
                      r"nav: times 1854-.* are not all within 1990-2100 UTC"),
    "chem with 0 rows": (_table("chem", lambda d: d.iloc[:0]), r"chem: the table has 0 rows"),
    "threshold -0.5": (_meta(lambda d: d["chem"].update(threshold=-0.5)),
                       r"chem: threshold -0.5 must be in \(0, full_scale 5.0\]"),
    "full scale inf": (_meta(lambda d: d["chem"].update(full_scale=float("inf"))),
                       r"chem: full_scale inf must be a finite number above 0"),
    "threshold as text": (_meta(lambda d: d["chem"].update(threshold="0.2")),
                          r"chem.threshold: must be a number, got '0.2'"),
    "rows as text": (_meta(lambda d: d["streams"]["nav"].update(rows="60")),
                     r"streams.nav.rows: must be a whole number, got '60'"),
    "origin latitude true": (_meta(lambda d: d["origin"].update(lat=True)),
                             r"origin.lat: must be a number, got True"),
    "origin latitude 1000": (_meta(lambda d: d["origin"].update(lat=1000.0)),
                             r"origin: origin latitude 1000.0 is not in \[-90, 90\]"),
    "source x inf": (_meta(lambda d: d["source"].update(x_m=float("inf"))),
                     r"source: values must be finite"),
    "50,000 nesting levels": (_deep, r"mission.json: cannot read JSON: nested too deeply"),
    "t0 in the year 2500": (_meta(lambda d: d.update(t0_utc="2500-01-01T00:00:00Z")),
                            r"t0_utc: '2500-01-01T00:00:00Z' is not an ISO 8601 time between "
                            r"the years 1677 and 2262"),
    "t0 now": (_meta(lambda d: d.update(t0_utc="now")), r"'now' is not an ISO 8601 time"),
}
"""Ways to damage a written ``small_mission`` and the problem ``validate`` must list for each."""


@pytest.fixture(name="rewrite_table")
def rewrite_table_fixture():
    """The ``rewrite_table`` helper."""
    return rewrite_table


@pytest.fixture(name="rewrite_meta")
def rewrite_meta_fixture():
    """The ``rewrite_meta`` helper."""
    return rewrite_meta


@pytest.fixture(params=sorted(TAMPERINGS))
def tampered(request, tmp_path) -> tuple[Path, str]:
    """A ``small_mission`` written to tmp_path and tampered: its path and the expected problem."""
    edit, problem = TAMPERINGS[request.param]
    path = small_mission().write(tmp_path / "m")
    edit(path)
    return path, problem


def assert_declares_as_online(runner, mission_dir: Path, online: dict) -> None:
    """``cptlogs declare`` of ``mission_dir`` gives the vehicle's own online declaration
    (``online``: a sample's ``*.online.json``): same time, place, LCDPs and hits."""
    from cptlogs.cli.main import cli

    result = runner.invoke(cli, ["declare", str(mission_dir), "--json"])
    assert result.exit_code == 0, result.output
    declared = json.loads(result.stdout)
    assert declared["declared"] is online["declared"] is True
    assert declared["t_s"] == pytest.approx(online["t_s"], abs=1e-6)
    assert (declared["x_m"], declared["y_m"]) == pytest.approx((online["x_m"], online["y_m"]),
                                                               abs=1e-6)
    assert declared["n_evaluations_seen"] == online["n_lcdps_seen"]  # LCDPs for LCDP methods
    assert declared["n_hits"] == online["n_hits"]
