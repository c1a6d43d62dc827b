"""A simulated run as a mission dataset: which samples are written, and the metadata.

Streams (times are ``t0 + k dt``, integer nanoseconds):

- ``chem``: every step (the fluorometer samples at the simulation rate), so the
  offline replay sees exactly the hits and gaps the vehicle saw online;
- ``nav``: measured position, compass heading and speed through the water at
  ``nav_rate_hz``, plus every odor-hit step (the vehicle logs its position with
  each detection), so an LCDP's position needs no interpolation;
- ``flow``: the ADCP measurement (with its direction noise) at ``flow_rate_hz``,
  plus every step at which the declarer evaluated online (the measurement it used);
  nav and flow at every step when the declarer reads every sample
  (:attr:`~cptlogs.replay.method.Method.every_sample`);
- ``behavior``: one row per mode change.

Every stream also holds the last step.  ``source`` is the true source in the
local frame; without an ``origin`` lat/lon are null, with one (a geographic anchor
of the local frame, ``cptlogs.geo``) nav and source also get lat/lon.
``attributes.simulator`` holds the parameters, the seed, the declarer flown with its
parameters (``declarer``: ``{"method", "params"}``, what ``cptlogs declare`` replays by
default) and the online result.
``filaments.parquet`` (optional) holds filament snapshots (``t_s, x_m, y_m, r_m``) and
``flowfield.parquet`` the flow grid at the same times (``t_s, x_m, y_m, east_mps,
north_mps``); both are simulator extras, not part of the dataset format.
"""

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from cptlogs.dataset import ChemInfo, Mission, OriginLike, Source, as_origin
from cptlogs.dataset.mission import MISSION_OUTPUT
from cptlogs.files.atomic import atomic_dir
from cptlogs.geo import LocalFrame
from cptlogs.replay.declare import RECORDED_KEY
from cptlogs.sim.behaviours import MODE_NAMES
from cptlogs.sim.run import SimResult
from cptlogs.timefmt import NS_PER_S, parse_iso_ns, to_utc_series

T0_UTC = "2026-01-01T00:00:00Z"
SNAPSHOT_FILE = "filaments.parquet"
FLOWFIELD_FILE = "flowfield.parquet"


def to_mission(result: SimResult, mission_id: str | None = None,
               t0_utc: str = T0_UTC, origin: OriginLike | None = None) -> Mission:
    """The mission dataset of ``result`` (see the module docstring for what is written).

    ``origin``: degrees WGS84 of the local frame's (0, 0), to add lat/lon: an
    :class:`~cptlogs.dataset.meta.Origin`, ``(lat, lon)`` or ``"LAT,LON"``
    (see :func:`cptlogs.dataset.meta.as_origin`).
    """
    origin = as_origin(origin)
    p = result.params
    t0_ns = parse_iso_ns(t0_utc, "t0_utc")
    step_ns = round(p.dt_s * NS_PER_S)
    n = len(result.t_s)
    steps = np.arange(n)
    times = to_utc_series(t0_ns + steps * step_ns)
    last = steps == n - 1
    every = p.declarer_spec()[0].every_sample
    nav_rows = sample_mask(steps, p.nav_rate_hz, p.dt_s) | result.hits | last | every
    flow_rows = sample_mask(steps, p.flow_rate_hz, p.dt_s) | last | every
    evaluated = np.rint(result.lcdps["t_eval_s"].to_numpy() / p.dt_s).astype(int)
    flow_rows[evaluated[evaluated < n]] = True
    changes = np.flatnonzero(np.r_[True, result.mode[1:] != result.mode[:-1]])
    nav = pd.DataFrame({"time": times[nav_rows].to_numpy(), "x_m": result.nav_x_m[nav_rows],
                        "y_m": result.nav_y_m[nav_rows],
                        "heading_deg": result.heading_deg[nav_rows],
                        "speed_mps": result.speed_mps[nav_rows]})
    flow = pd.DataFrame({"time": times[flow_rows].to_numpy(),
                         "east_mps": result.flow_east_mps[flow_rows],
                         "north_mps": result.flow_north_mps[flow_rows]})
    chem = pd.DataFrame({"time": times.to_numpy(), "value": result.chem_v})
    behavior = pd.DataFrame({"time": times[changes].to_numpy(),
                             "mode": np.asarray(MODE_NAMES, dtype=object)[result.mode[changes]]})
    source = Source(lat=None, lon=None, x_m=p.source_x_m, y_m=p.source_y_m)
    if origin is not None:
        frame = LocalFrame(origin.lat, origin.lon)
        nav["lat"], nav["lon"] = frame.to_latlon(nav["x_m"], nav["y_m"])
        lat, lon = frame.to_latlon(p.source_x_m, p.source_y_m)
        source = Source(lat=float(lat), lon=float(lon), x_m=p.source_x_m, y_m=p.source_y_m)
    return Mission.build(
        mission_id or f"sim-seed{result.seed}", nav=nav, flow=flow, chem=chem,
        behavior=behavior, origin=origin,
        chem_info=ChemInfo(units="V", full_scale=p.full_scale_v, threshold=p.threshold_v),
        source=source, attributes={"simulator": simulator_attributes(result)},
    )


def sample_mask(steps: np.ndarray, rate_hz: float, dt_s: float) -> np.ndarray:
    """Which of the step indices ``steps`` fall on a sample of a ``rate_hz`` stream."""
    every = max(1, round(1.0 / (rate_hz * dt_s)))
    return steps % every == 0


def simulator_attributes(result: SimResult) -> dict[str, Any]:
    """``attributes.simulator`` of ``mission.json``: parameters, seed, declarer and online
    result."""
    method, params = result.params.declarer_spec()
    return {
        "seed": result.seed,
        "observe": result.observe,
        "params": result.params.to_json(),
        RECORDED_KEY: {"method": method.name, "params": method.params_json(params)},
        "online": {
            "declared": result.declared,
            "t_s": _num(result.decl_t_s),
            "x_m": _num(result.decl_x_m),
            "y_m": _num(result.decl_y_m),
            "r_m": _num(result.decl_r_m),
            "error_m": _num(result.error_m),
            "n_lcdps_seen": result.decl_n_lcdps,
            "n_lcdps": len(result.lcdps),
            "n_hits": result.n_hits,
            "end": result.end,
            "duration_s": float(result.t_s[-1]),
        },
    }


def _num(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def write_mission(result: SimResult, path: Path | str, force: bool = False,
                  mission_id: str | None = None, origin: OriginLike | None = None) -> Mission:
    """Write ``result`` as a mission dataset (and its filament and flow snapshots, if any),
    atomically.

    Returns the mission written; an existing ``path`` is replaced only with ``force``.
    ``mission_id`` and ``origin`` as for :func:`to_mission`.
    """
    path = Path(path)
    mission = to_mission(result, mission_id, origin=origin)
    with atomic_dir(path, MISSION_OUTPUT, force=force) as tmp:
        mission.write_files(tmp)
        for table, name in ((result.snapshots, SNAPSHOT_FILE),
                            (result.flow_snapshots, FLOWFIELD_FILE)):
            if table is not None:
                pq.write_table(pa.Table.from_pandas(table, preserve_index=False),
                               tmp / name, compression="zstd")
    return replace(mission, path=path)

