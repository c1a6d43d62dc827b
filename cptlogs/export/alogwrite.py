"""Write a mission as a MOOS-IvP alog, with the variable names of the ``moos-nav`` profile.

The inverse of ``cptlogs ingest FILE.alog`` (which applies ``moos-nav`` to the
streams no profile names): a pLogger-style ``%%`` header with ``LOGSTART`` (the
mission's first time), then one line ``TIME VARIABLE SOURCE VALUE`` per value,
in time order, the values of one row of a stream at one time (one cycle).  Nav
gets both NAV_X/NAV_Y and, with an origin, NAV_LAT/NAV_LONG; the alog records no
datum (a MOOS alog never does), so ingest it with the mission's origin.  A
``.gz`` name writes gzip.  The header line :data:`STAMP` marks the file as
cptlogs' own, so force may replace it.
"""

import gzip
import io
import time
from pathlib import Path

import numpy as np
import pandas as pd

from cptlogs.dataset.mission import Mission
from cptlogs.export import FIELDS
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import GENERATOR, FileOutput
from cptlogs.ingest.alog import DEFAULT_PROFILE
from cptlogs.ingest.alogscan import head_text
from cptlogs.ingest.profile import load_profile, shipped_profiles
from cptlogs.timefmt import NS_PER_S, series_ns

STAMP = f"%% WRITER:        {GENERATOR} export"
"""The header line that marks an alog as written by cptlogs."""
ALOG_OUTPUT = FileOutput("a MOOS alog", lambda path: STAMP.encode() in head_text(path))
"""An alog as an output: ours when its header holds :data:`STAMP`."""
SOURCES = {"nav": "pNav", "flow": "iADCP", "chem": "iFluorometer", "behavior": "pHelmIvP"}
"""The MOOS app written as the SOURCE of each stream's variables."""


def write_alog(mission: Mission, path: Path | str, force: bool = False) -> Path:
    """Write ``mission`` as a MOOS alog at ``path`` (gzip when it ends in ``.gz``), atomically."""
    path = Path(path)
    lines = _body(mission)
    start_ns = min(t for t, _ in lines) if lines else 0
    start_ns -= start_ns % 1_000_000
    text = _header(path, start_ns) + "".join(
        f"{_seconds(t - start_ns):<13} {line}\n" for t, line in lines)
    data = text.encode("utf-8")
    if path.name.lower().endswith(".gz"):
        buffer = io.BytesIO()
        with gzip.GzipFile(filename="", mode="wb", fileobj=buffer, mtime=0) as gz:
            gz.write(data)
        data = buffer.getvalue()
    with atomic_file(path, force=force, kind=ALOG_OUTPUT) as tmp:
        tmp.write_bytes(data)
    return path


def _header(path: Path, start_ns: int) -> str:
    date = time.strftime("%a %b %d %H:%M:%S %Y", time.gmtime(start_ns // NS_PER_S))
    return (f"%% LOGFILE:       {path.name}\n%% FILEDATE:      {date}\n"
            f"%% LOGSTART           {_seconds(start_ns)}\n{STAMP}\n" + "%" * 80 + "\n")


def _seconds(ns: int) -> str:
    """Nanoseconds as decimal seconds: 3 decimals when whole milliseconds, else 9."""
    whole, frac = divmod(int(ns), NS_PER_S)
    return f"{whole}.{frac // 1_000_000:03d}" if frac % 1_000_000 == 0 else f"{whole}.{frac:09d}"


def _body(mission: Mission) -> list[tuple[int, str]]:
    """(time ns, ``VARIABLE SOURCE VALUE``) of every value, sorted by time, streams in order."""
    names = load_profile(shipped_profiles()[DEFAULT_PROFILE])
    lines = []
    for spec in names.specs():
        if spec.stream not in mission.streams:
            continue
        table = mission.table(spec.stream)
        times = series_ns(table["time"])
        for column, role in FIELDS[spec.stream].items():
            if column not in table or not table[column].notna().any():
                continue
            prefix = f"{spec.fields[role]:<16} {SOURCES[spec.stream]:<14} "
            lines += [(int(t), prefix + _value(v))
                      for t, v in zip(times, table[column].to_numpy(dtype=object), strict=True)
                      if not pd.isna(v)]
    order = np.argsort(np.array([t for t, _ in lines], dtype=np.int64), kind="stable")
    return [lines[i] for i in order]


def _value(value: str | float) -> str:
    if isinstance(value, str):
        return " ".join(value.splitlines())
    return repr(float(value))
