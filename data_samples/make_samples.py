"""Make the hand-made sample missions of data_samples/ (until simulated ones replace them).

This is *not* the simulator: the track is a scripted polyline (lawn-mower search,
zig-zags up the plume, cloverleaf loops near the source, return), the plume is
an analytic meandering band downstream of the source with random
intermittency, and the current is a mean flow of 1 m/s toward east with slow
sinusoidal meander and noise.  It exists so that ingest, declare and the demo
have realistic-looking logs in both default layouts:

- ``duck_mission.mcap``: MCAP, nav in lat/lon around an origin off Duck, NC
  (the site of the paper's 2003 in-water tests), with a ``cpt`` metadata record.
- ``sci_mission/``: CSV folder, nav in local x/y metres only.

Run: ``python data_samples/make_samples.py`` (seeded: the output is the same
every time).
"""

from pathlib import Path

import numpy as np
import pandas as pd

from cptlogs import Mission
from cptlogs.angles import wrap360
from cptlogs.dataset import Origin, Source
from cptlogs.export import write_csv, write_mcap
from cptlogs.geo import LocalFrame

HERE = Path(__file__).resolve().parent
SOURCE_XY_M = (20.0, 0.0)
SPEED_MPS = 1.5
NAV_HZ, FLOW_HZ, CHEM_HZ = 10.0, 1.0, 20.0
T0_NS = 1_055_000_000 * 10**9  # 2003-06-07T15:33:20Z, the month of the Duck tests


def track_waypoints() -> tuple[np.ndarray, list[str]]:
    """Waypoints (x, y metres) and the behaviour name of the leg that ends at each."""
    points, modes = [(80.0, -30.0)], ["find"]
    for i, x in enumerate((80.0, 72.0, 64.0)):  # lawn-mower legs across the mean flow
        points += [(x, 30.0 if i % 2 == 0 else -30.0), (x - 8.0, 30.0 if i % 2 == 0 else -30.0)]
        modes += ["find", "find"]
    for j, x in enumerate(np.arange(54.0, 22.0, -4.0)):  # zig-zags up the plume
        side = 1.0 if j % 2 == 0 else -1.0
        points.append((x, side * (2.0 + 0.12 * (x - SOURCE_XY_M[0]))))
        modes.append("track")
    for _ in range(3):  # cloverleaf loops around the last detections near the source
        cx, cy = SOURCE_XY_M[0] + 2.0, 0.0
        for angle in (45.0, 135.0, 225.0, 315.0):
            a = np.radians(angle)
            points += [(cx + 6.0 * np.cos(a), cy + 6.0 * np.sin(a)), (cx, cy)]
            modes += ["reacquire", "reacquire"]
    points.append((80.0, -30.0))
    modes.append("return")
    return np.array(points), modes


def sample_track(points: np.ndarray, modes: list[str], rate_hz: float):
    """Positions, headings and leg index at ``rate_hz`` along the polyline at SPEED_MPS."""
    legs = np.diff(points, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    ends = np.concatenate([[0.0], np.cumsum(lengths)])
    s = np.arange(0.0, ends[-1], SPEED_MPS / rate_hz)
    leg = np.clip(np.searchsorted(ends, s, side="right") - 1, 0, len(legs) - 1)
    frac = (s - ends[leg]) / lengths[leg]
    xy = points[leg] + legs[leg] * frac[:, None]
    heading = wrap360(np.degrees(np.arctan2(legs[leg, 0], legs[leg, 1])))
    return xy, heading, leg


def plume_value(x: np.ndarray, y: np.ndarray, t: np.ndarray,
                rng: np.random.Generator) -> np.ndarray:
    """Fluorometer volts: an intermittent meandering band downstream of the source."""
    dx = x - SOURCE_XY_M[0]
    centre = 0.08 * np.clip(dx, 0, None) * np.sin(2 * np.pi * (t - dx) / 60.0)
    width = 0.6 + 0.12 * np.clip(dx, 0, None)
    inside = (dx > -0.5) & (np.abs(y - centre) < width)
    patch = rng.random(len(t)) < 0.55  # filament intermittency
    noise = np.abs(rng.normal(0.02, 0.02, len(t)))
    peak = 0.25 + 3.0 * np.exp(-np.abs(y - centre) / width) * np.exp(-np.clip(dx, 0, None) / 60)
    return np.where(inside & patch, np.minimum(peak, 5.0), np.minimum(noise, 0.15))


def make_mission(mission_id: str, seed: int, origin: Origin | None) -> Mission:
    """One sample mission, fully determined by ``seed``."""
    rng = np.random.default_rng(seed)
    points, modes = track_waypoints()
    xy, heading, leg = sample_track(points, modes, NAV_HZ)
    t_nav = np.arange(len(xy)) / NAV_HZ
    t_chem = np.arange(0.0, t_nav[-1], 1.0 / CHEM_HZ)
    x_chem, y_chem = np.interp(t_chem, t_nav, xy[:, 0]), np.interp(t_chem, t_nav, xy[:, 1])
    t_flow = np.arange(0.0, t_nav[-1], 1.0 / FLOW_HZ)
    east = 1.0 + 0.08 * np.sin(2 * np.pi * t_flow / 120.0) + rng.normal(0, 0.02, len(t_flow))
    north = 0.1 * np.sin(2 * np.pi * t_flow / 90.0) + rng.normal(0, 0.02, len(t_flow))
    changes = np.flatnonzero(np.r_[True, np.diff(leg) != 0])
    mode_of_leg = [modes[i + 1] for i in range(len(points) - 1)]
    behavior = pd.DataFrame({"time": _utc(t_nav[changes]),
                             "mode": [mode_of_leg[leg[i]] for i in changes]})
    behavior = behavior[behavior["mode"].ne(behavior["mode"].shift())]
    nav = pd.DataFrame({"time": _utc(t_nav), "x_m": xy[:, 0], "y_m": xy[:, 1],
                        "depth_m": 5.0 + rng.normal(0, 0.05, len(t_nav)),
                        "altitude_m": 3.0 + rng.normal(0, 0.05, len(t_nav)),
                        "heading_deg": heading, "speed_mps": np.full(len(t_nav), SPEED_MPS)})
    source = Source(lat=None, lon=None, x_m=SOURCE_XY_M[0], y_m=SOURCE_XY_M[1])
    if origin is not None:
        frame = LocalFrame(origin.lat, origin.lon)
        nav["lat"], nav["lon"] = frame.to_latlon(nav["x_m"], nav["y_m"])
        lat, lon = frame.to_latlon(*SOURCE_XY_M)
        source = Source(lat=float(lat), lon=float(lon), x_m=None, y_m=None)
    return Mission.build(
        mission_id,
        nav=nav,
        flow=pd.DataFrame({"time": _utc(t_flow), "east_mps": east, "north_mps": north}),
        chem=pd.DataFrame({"time": _utc(t_chem),
                           "value": plume_value(x_chem, y_chem, t_chem, rng)}),
        behavior=behavior,
        origin=origin,
        source=source,
    )


def _utc(t_s: np.ndarray) -> pd.Series:
    return pd.Series(pd.to_datetime(T0_NS + np.round(t_s * 1e9).astype(np.int64), utc=True))


def main() -> None:
    duck = make_mission("duck-sample", seed=7, origin=Origin(36.1833, -75.7500))
    write_mcap(duck, HERE / "duck_mission.mcap", force=True)
    sci = make_mission("sci-sample", seed=11, origin=None)
    write_csv(sci, HERE / "sci_mission", force=True)


if __name__ == "__main__":
    main()
