"""Check a mission directory against format version 1 and say everything that is wrong."""

from pathlib import Path

import numpy as np

from cptlogs.atomic import leftovers
from cptlogs.dataset.mission import Mission, stream_info
from cptlogs.dataset.schema import STREAMS, TABLES, table_file
from cptlogs.errors import DatasetError
from cptlogs.geo import LocalFrame
from cptlogs.timefmt import series_ns

POSITION_TOLERANCE_M = 0.01
"""How far stored x/y may be from the projection of stored lat/lon."""


def validate(path: Path | str) -> list[str]:
    """Problems found in the mission at ``path`` (empty when it is valid).

    A structural problem (unreadable metadata, a table with the wrong columns)
    stops the check at the first one; content problems are all listed.  Opening
    the mission finishes an interrupted replace of it; what such a write left
    that cptlogs could not resolve is listed too.
    """
    path = Path(path)
    try:
        mission = Mission.open(path)
    except DatasetError as err:
        return [str(err), *leftovers(path)]
    problems = [f"{path / table_file(s)} exists but mission.json does not list {s!r}"
                for s in STREAMS if (path / table_file(s)).exists() and s not in mission.streams]
    return leftovers(path) + problems + check_mission(mission)


def check_mission(mission: Mission) -> list[str]:
    """Content problems of an opened mission: order, ranges, nulls, consistency."""
    problems = []
    meta = mission.meta
    for stream in mission.streams:
        table = mission.table(stream)
        t = series_ns(table["time"])
        if len(t) and np.any(np.diff(t) < 0):
            problems.append(f"{stream}: times are not in order")
        nulls = [c for c in _required(stream) if table[c].isna().any()]
        if nulls:
            problems.append(f"{stream}: required columns {nulls} have nulls")
        if len(t) and stream_info(table) != meta.streams[stream]:
            problems.append(f"{stream}: mission.json streams entry does not match the table")
    starts = [series_ns(mission.table(s)["time"]).min() for s in mission.streams]
    if starts and min(starts) != meta.t0_ns:
        problems.append("t0_utc is not the earliest sample of any stream")
    if mission.nav is not None:
        problems += _check_nav(mission)
    chem = meta.chem
    if not (0 < chem.threshold <= chem.full_scale):
        problems.append(f"chem: threshold {chem.threshold} must be in (0, full_scale "
                        f"{chem.full_scale}]")
    problems += _check_source(mission)
    return problems


def _required(stream: str) -> list[str]:
    return [c.name for c in TABLES[stream] if not c.nullable]


def _check_nav(mission: Mission) -> list[str]:
    nav = mission.table("nav")
    problems = []
    heading = nav["heading_deg"].dropna()
    if ((heading < 0) | (heading >= 360)).any():
        problems.append("nav: heading_deg outside [0, 360)")
    if (nav["lat"].abs() > 90).any() or (nav["lon"].abs() > 180).any():
        problems.append("nav: lat/lon outside [-90, 90] / [-180, 180]")
    both = nav["lat"].notna() & nav["lon"].notna()
    origin = mission.meta.origin
    if both.any() and origin is None:
        problems.append("nav has lat/lon but mission.json has no origin")
    elif both.any():
        frame = LocalFrame(origin.lat, origin.lon)
        x, y = frame.to_xy(nav.loc[both, "lat"], nav.loc[both, "lon"])
        worst = float(np.max(np.hypot(x - nav.loc[both, "x_m"], y - nav.loc[both, "y_m"])))
        if worst > POSITION_TOLERANCE_M:
            problems.append(f"nav: x_m/y_m differ from the projected lat/lon by up to "
                            f"{worst:.3f} m")
    return problems


def _check_source(mission: Mission) -> list[str]:
    source, origin = mission.meta.source, mission.meta.origin
    if source is None:
        return []
    if source.x_m is None and source.lat is None:
        return ["source: neither x_m/y_m nor lat/lon given"]
    if None in (source.x_m, source.y_m, source.lat, source.lon) or origin is None:
        return []
    x, y = LocalFrame(origin.lat, origin.lon).to_xy(source.lat, source.lon)
    if np.hypot(x - source.x_m, y - source.y_m) > POSITION_TOLERANCE_M:
        return ["source: x_m/y_m do not match lat/lon in the mission's frame"]
    return []
