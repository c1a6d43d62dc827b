"""The data of the report's interactive replay: what the declarer saw and did, in time.

:func:`replay_model` turns a mission and its :class:`~cptlogs.replay.declare.Declaration`
into a :class:`ReplayModel`, and :meth:`ReplayModel.to_json` into the JSON document the
page reads (``docs/report.md``, *Interactive replay*).  Nothing of the declaration is
recomputed in the page: the LCDPs and the evaluations (R, decision, box corners, the
box's members) are the replay's own table, every row of it, and the up-flow order of the
LCDPs each evaluation holds is the SIZ_M kernel's own (:func:`held_upflow`).  Only what
is drawn and not used by the declarer is decimated: the track is simplified within
:data:`TRACK_TOLERANCE_M`, hits are drawn as runs, and the fluorometer trace as its
minimum and maximum per time bin.  Other declarers replayed over the same mission
(:class:`OtherDeclarer`) are layers of their own: their LCDPs, evaluations and
declaration, and for ``likelihood`` the posterior map at its evaluation times
(:mod:`cptlogs.report.posteriorlayer`).
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import pandas as pd

from cptlogs.angles import flow_direction_speed
from cptlogs.dataset import Mission
from cptlogs.evaluation.table2 import VALID_RADIUS_M
from cptlogs.geo import LocalFrame
from cptlogs.jit.tiered import interpreted
from cptlogs.replay.declare import Declaration
from cptlogs.replay.siz import siz_evaluate_box
from cptlogs.report import layers, style
from cptlogs.report.mapplot import ARROW_SHARE, drawn_runs, modes_at_nav
from cptlogs.report.posteriorlayer import posterior_layer
from cptlogs.report.simplify import simplify
from cptlogs.timefmt import iso_utc, iso_utc_array

TRACK_TOLERANCE_M = 0.03
"""The simplified track and hit runs stay within this distance (m) of every fix."""
HIT_RUN_GAP_S = 1.0
"""Hits at most this far apart (s) are one hit run, drawn as one stroke along the track."""
CHEM_BINS = 2000
"""A fluorometer trace of more than twice this many samples is drawn as its minimum and
maximum in this many time bins (every excursion above the threshold stays visible)."""
MAX_SERIES = 20_000
"""Flow samples drawn at most; more are thinned to every k-th (the map's flow vector at t
reads the same thinned samples)."""
EVENT_KINDS = ("hit run", "LCDP", "evaluation", "behaviour", "declaration")
"""What the page's event stepping visits, as the events table names them."""
COORD_DIGITS = 3
"""Decimals (mm, ms) of the drawn-only coordinates and times (track, hits, series)."""
LIKELIHOOD_COLUMNS = ("mass", "mode_x_m", "mode_y_m", "n_detections")
"""The ``likelihood`` evaluations' own columns the page shows (``likelihood_kernel``)."""
OTHER_COLORS = tuple(style.OKABE_ITO[c] for c in ("sky blue", "bluish green", "vermillion",
                                                   "orange", "blue"))
"""The colours of the other declarers' layers, in the order given (then again)."""


@dataclass(frozen=True)
class OtherDeclarer:
    """Another declarer's replay of the mission, drawn as its own layer: its ``label``
    (the method, and the parameters in which it differs from its defaults), ``color``,
    its LCDPs (an LCDP method's; none for another), its evaluations (``t_eval_s``,
    ``declared``, ``est_x_m``, ``est_y_m``, and :data:`LIKELIHOOD_COLUMNS`), its
    declaration (as the primary's in ``meta``) and its posterior layer (``likelihood``)."""

    label: str
    method: str
    params: dict[str, Any]
    color: str
    lcdps: pd.DataFrame
    evaluations: pd.DataFrame
    declared: dict[str, Any] | None
    posterior: dict[str, Any] | None

    def to_json(self) -> dict[str, Any]:
        return {"label": self.label, "method": self.method, "params": self.params,
                "color": self.color, "lcdps": _columns(self.lcdps),
                "evaluations": _columns(self.evaluations), "declared": self.declared,
                "posterior": self.posterior}


@dataclass(frozen=True)
class TimedLines:
    """Polylines drawn up to a time: points in time order, runs separated by a NaN point
    whose time is the run's last (so a prefix of the arrays is the lines up to t)."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray

    def to_json(self) -> dict[str, list]:
        return {"t": _rounded(self.t_s), "x": _rounded(self.x_m), "y": _rounded(self.y_m)}


@dataclass(frozen=True)
class ReplayModel:
    """Everything the replay page draws (times in s since the mission's ``t0``, positions
    in m east and north of the local frame's origin)."""

    meta: dict[str, Any]
    track: dict[str, TimedLines]
    hits: TimedLines
    lcdps: pd.DataFrame
    evaluations: pd.DataFrame
    chem: pd.DataFrame
    flow: pd.DataFrame
    modes: pd.DataFrame
    events: pd.DataFrame
    posterior: dict[str, Any] | None = None
    others: tuple[OtherDeclarer, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """The JSON document of the page (NaN as ``null``)."""
        return {"meta": self.meta, "posterior": self.posterior,
                "others": [other.to_json() for other in self.others],
                "track": {mode: lines.to_json() for mode, lines in self.track.items()},
                "hits": self.hits.to_json(),
                "lcdps": _columns(self.lcdps), "evaluations": _columns(self.evaluations),
                "chem": _columns(self.chem, COORD_DIGITS),
                "flow": _columns(self.flow, COORD_DIGITS),
                "modes": _columns(self.modes), "events": _columns(self.events)}


def replay_model(mission: Mission, result: Declaration,
                 others: Sequence[Declaration] = ()) -> ReplayModel:
    """The replay of ``result`` (a replay of ``mission``, which has nav, chem and flow),
    with ``others`` (more replays of ``mission``) as layers of their own."""
    at_nav = modes_at_nav(mission)
    track = track_lines(mission, at_nav)
    lcdps = lcdp_rows(mission, result)
    evaluations = evaluation_rows(result)
    hits = hit_runs(mission, result.threshold)
    modes = mode_runs(mission, at_nav)
    labels = declarer_labels([result, *others])
    layers_ = tuple(other_declarer(mission, other, label, OTHER_COLORS[k % len(OTHER_COLORS)])
                    for k, (other, label) in enumerate(zip(others, labels[1:], strict=True)))
    meta = _meta(mission, result, at_nav) | {"label": labels[0]}
    return ReplayModel(
        meta=meta, track=track, hits=hits, lcdps=lcdps,
        evaluations=evaluations, chem=chem_envelope(mission), flow=flow_rows(mission),
        modes=modes, events=events(lcdps, evaluations, hits, modes, result, layers_),
        posterior=posterior_layer(mission, result), others=layers_)


def declarer_labels(results: Sequence[Declaration]) -> list[str]:
    """Each replay's label: its method's name, then the parameters (but the threshold,
    each mission's own by default) in which it differs from the method's defaults
    (``siz_m eps_m=3.0``)."""
    out = []
    for result in results:
        defaults = result.method.defaults()
        changed = [f"{f.name}={getattr(result.params, f.name)}" for f in fields(defaults)
                   if f.name != "threshold"
                   and getattr(result.params, f.name) != getattr(defaults, f.name)]
        out.append(" ".join([result.method.name, *changed]))
    return out


def other_declarer(mission: Mission, result: Declaration, label: str,
                   color: str) -> OtherDeclarer:
    """The layer of ``result``, another replay of ``mission``."""
    lcdps = lcdp_rows(mission, result)[["t_last_s", "x_m", "y_m"]]
    evaluations = evaluation_rows(result)
    keep = [c for c in ("t_eval_s", "declared", "est_x_m", "est_y_m", *LIKELIHOOD_COLUMNS)
            if c in evaluations]
    return OtherDeclarer(label=label, method=result.method.name,
                         params=result.params_json(), color=color, lcdps=lcdps,
                         evaluations=evaluations[keep].reset_index(drop=True),
                         declared=_declared(result),
                         posterior=posterior_layer(mission, result))


def _declared(result: Declaration) -> dict[str, Any] | None:
    """The declaration as ``declare --json`` gives it (``None`` without one)."""
    if not result.declared:
        return None
    return {"t_s": result.t_s, "x_m": result.x_m, "y_m": result.y_m,
            "time_utc": result.time_utc, "lat": result.lat, "lon": result.lon,
            "error_m": result.error_m}


def _meta(mission: Mission, result: Declaration, modes: np.ndarray | None) -> dict[str, Any]:
    x, y = (mission.table("nav")[c].to_numpy(float) for c in ("x_m", "y_m"))
    t = mission.t_s("nav")
    source = layers.source_xy(mission)
    speed = np.hypot(*mission.flow_at(mission.t_s("flow")))
    span = max(float(np.ptp(x)), float(np.ptp(y)), 1.0)
    median = float(np.median(speed)) if len(speed) else 0.0
    declared = _declared(result)
    return {
        "mission": mission.meta.mission_id, "t0_utc": iso_utc(mission.meta.t0_ns),
        "time_label": style.time_label(mission),
        "t_start_s": float(t[0]), "t_end_s": float(max(t[-1], mission.t_s("chem")[-1])),
        "method": result.method.name, "params": result.params_json(),
        "threshold": result.threshold, "chem_units": mission.meta.chem.units,
        "declared": declared,
        "source": None if source is None else {"x_m": source[0], "y_m": source[1]},
        "valid_radius_m": VALID_RADIUS_M,
        "arrow_m_per_mps": ARROW_SHARE * span / (median or 1.0),
        "latlon": latlon_linear(mission, (float(np.mean([x.min(), x.max()])),
                                          float(np.mean([y.min(), y.max()])))),
        "mode_colors": {} if modes is None else
        {m: c for m, (c, _) in style.mode_styles(modes).items()},
        "track_tolerance_m": TRACK_TOLERANCE_M, "hit_run_gap_s": HIT_RUN_GAP_S,
    }


def latlon_linear(mission: Mission, centre: tuple[float, float]) -> dict[str, float] | None:
    """The cursor readout's lat/lon as a linear function of x, y (m) about ``centre``:
    the local frame's projection there and its derivatives over 100 m (``None`` without
    an origin)."""
    origin = mission.meta.origin
    if origin is None:
        return None
    cx, cy = centre
    step = 100.0
    lat, lon = LocalFrame(origin.lat, origin.lon).to_latlon([cx, cx + step, cx],
                                                            [cy, cy, cy + step])
    dlon = (lon[1:] - lon[0] + 180) % 360 - 180  # across the antimeridian too
    return {"x_m": cx, "y_m": cy, "lat": float(lat[0]), "lon": float(lon[0]),
            "dlat_dx": float(lat[1] - lat[0]) / step, "dlat_dy": float(lat[2] - lat[0]) / step,
            "dlon_dx": float(dlon[0]) / step, "dlon_dy": float(dlon[1]) / step}


def track_lines(mission: Mission, modes: np.ndarray | None) -> dict[str, TimedLines]:
    """The track as the static map draws it (one run per behaviour mode, ``modes`` at each
    fix, :func:`~cptlogs.report.mapplot.modes_at_nav`, short runs in the mode before them:
    :func:`~cptlogs.report.mapplot.drawn_runs`), simplified, by mode (``"track"`` without
    a behaviour log)."""
    x, y = (mission.table("nav")[c].to_numpy(float) for c in ("x_m", "y_m"))
    t = mission.t_s("nav")
    keys = modes if modes is not None else np.full(len(x), "track", dtype=object)
    runs, _ = drawn_runs(keys, t)
    if not runs:
        runs = [(0, len(x) - 1, keys[0])]
    pieces: dict[str, list[np.ndarray]] = {}
    for a, b, mode in runs:
        keep = np.flatnonzero(simplify(x[a:b + 1], y[a:b + 1], TRACK_TOLERANCE_M)) + a
        pieces.setdefault(str(mode), []).append(keep)
    return {mode: _joined(t, x, y, runs_) for mode, runs_ in pieces.items()}


def _joined(t: np.ndarray, x: np.ndarray, y: np.ndarray,
            runs: list[np.ndarray]) -> TimedLines:
    """Runs of indices into ``t, x, y`` as one :class:`TimedLines`, a NaN point after each."""
    ts, xs, ys = [], [], []
    for index in runs:
        ts += [t[index], t[index[-1:]]]
        xs += [x[index], [np.nan]]
        ys += [y[index], [np.nan]]
    return TimedLines(np.concatenate(ts), np.concatenate(xs), np.concatenate(ys))


def hit_runs(mission: Mission, threshold: float) -> TimedLines:
    """The hits (chem value > ``threshold``) as runs of hits at most :data:`HIT_RUN_GAP_S`
    apart, each the vehicle's positions at its hits, simplified; a run of one hit is a
    stroke to a point 1 mm east, so it is drawn."""
    t_chem = mission.t_s("chem")
    t = t_chem[mission.table("chem")["value"].to_numpy(float) > threshold]
    x, y = mission.position_at(t)
    breaks = np.flatnonzero(np.diff(t) > HIT_RUN_GAP_S) + 1
    starts, ends = np.r_[0, breaks], np.r_[breaks, len(t)]
    single = starts[ends - starts == 1]
    runs = []
    for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
        if b - a == 1:  # its second point is appended after every hit
            runs.append(np.array([a, len(t) + np.searchsorted(single, a)]))
        elif b > a:
            runs.append(np.flatnonzero(simplify(x[a:b], y[a:b], TRACK_TOLERANCE_M)) + a)
    if not runs:
        return TimedLines(np.empty(0), np.empty(0), np.empty(0))
    return _joined(np.r_[t, t[single]], np.r_[x, x[single] + 1e-3], np.r_[y, y[single]],
                   runs)


def lcdp_rows(mission: Mission, result: Declaration) -> pd.DataFrame:
    """Every LCDP of the replay (an LCDP method's evaluations, one per LCDP): its number
    (1 = first), ``t_last_s``, its UTC time, position and the flow there."""
    table = result.lcdps
    if not result.method.per_lcdp:
        return pd.DataFrame({c: [] for c in ("n", "t_last_s", "utc", "x_m", "y_m",
                                             "f_dir_deg", "f_mag_mps")})
    utc = iso_utc_array(mission.meta.t0_ns + table["t_last_ns"].to_numpy(np.int64))
    return pd.DataFrame({"n": np.arange(1, len(table) + 1), "t_last_s": table["t_last_s"],
                         "utc": utc, "x_m": table["x_m"], "y_m": table["y_m"],
                         "f_dir_deg": table["f_dir_deg"], "f_mag_mps": table["f_mag_mps"]})


def evaluation_rows(result: Declaration) -> pd.DataFrame:
    """Every evaluation: ``t_eval_s``, ``declared``, the estimate, for ``likelihood`` its
    :data:`LIKELIHOOD_COLUMNS`, and for SIZ_M ``r_m``,
    the box corners (``box`` as ``[[x, y] x 4]``), ``members`` (the box's LCDPs, 0-based,
    most up-flow first) and ``held`` (:func:`held_upflow`)."""
    table = result.lcdps
    rows = pd.DataFrame({"t_eval_s": table["t_eval_s"], "declared": table["declared"],
                         "est_x_m": table["est_x_m"], "est_y_m": table["est_y_m"]})
    for name in LIKELIHOOD_COLUMNS:
        if name in table:
            rows[name] = table[name]
    if "r_m" not in table:
        return rows
    corners = np.stack([table[[f"box_x{i}_m", f"box_y{i}_m"]].to_numpy(float)
                        for i in range(4)], axis=1)
    rows["r_m"] = table["r_m"]
    rows["box"] = [c.tolist() if np.isfinite(c).all() else None for c in corners]
    rows["members"] = [list(map(int, m)) for m in table["box_members"]]
    rows["held"] = held_upflow(result)
    return rows


def held_upflow(result: Declaration) -> list[list[int]]:
    """For each SIZ_M evaluation, the LCDPs it holds (the last ``n_m``, 0-based), most
    up-flow first: the kernel's own order (``siz_evaluate_box`` asked for all ``n_m`` as
    its members); in time order when it did not evaluate (too few LCDPs, no flow)."""
    table, params = result.lcdps, result.params
    evaluate = interpreted(siz_evaluate_box)
    x, y = (np.ascontiguousarray(table[c], dtype=float) for c in ("x_m", "y_m"))
    east, north = (table[c].to_numpy(float) for c in ("eval_east_mps", "eval_north_mps"))
    held = []
    members = np.empty(params.n_m, dtype=np.int64)
    for k in range(len(table)):
        evaluate(x, y, k, east[k], north[k], params.eps_m, params.n_m, params.n_m,
                 params.n_ini, params.upflow, members)
        order = [int(i) for i in members if i >= 0]
        held.append(order or list(range(max(0, k - params.n_m + 1), k + 1)))
    return held


def chem_envelope(mission: Mission) -> pd.DataFrame:
    """The fluorometer trace to draw: every sample, or with more than 2 x
    :data:`CHEM_BINS`, the minimum and maximum of each bin at the bin's middle time."""
    t = mission.t_s("chem")
    value = mission.table("chem")["value"].to_numpy(float)
    if len(t) <= 2 * CHEM_BINS:
        return pd.DataFrame({"t_s": t, "value": value})
    starts = np.searchsorted(t, np.linspace(t[0], t[-1], CHEM_BINS + 1)[:-1])
    starts = np.unique(starts)
    ends = np.r_[starts[1:], len(t)]
    middle = (t[starts] + t[ends - 1]) / 2
    low = np.fmin.reduceat(value, starts)
    high = np.fmax.reduceat(value, starts)
    return pd.DataFrame({"t_s": np.repeat(middle, 2),
                         "value": np.column_stack([low, high]).ravel()})


def flow_rows(mission: Mission) -> pd.DataFrame:
    """The measured flow: time, east, north (m/s), speed and the direction it flows toward
    (deg), thinned beyond :data:`MAX_SERIES` samples."""
    flow = mission.table("flow")
    step = layers.thinning_step(len(flow), MAX_SERIES)
    t = mission.t_s("flow")[::step]
    east, north = (flow[c].to_numpy(float)[::step] for c in ("east_mps", "north_mps"))
    direction, speed = flow_direction_speed(east, north)
    return pd.DataFrame({"t_s": t, "east_mps": east, "north_mps": north, "speed_mps": speed,
                         "dir_deg": direction})


def mode_runs(mission: Mission, modes: np.ndarray | None) -> pd.DataFrame:
    """The behaviour band: ``t0_s, t1_s, mode`` of each run the track draws (``modes`` at
    each fix; none without a behaviour log)."""
    if modes is None:
        return pd.DataFrame({"t0_s": [], "t1_s": [], "mode": []})
    t = mission.t_s("nav")
    runs, _ = drawn_runs(modes, t)
    return pd.DataFrame({"t0_s": [t[a] for a, _, _ in runs], "t1_s": [t[b] for _, b, _ in runs],
                         "mode": [str(m) for _, _, m in runs]})


def events(lcdps: pd.DataFrame, evaluations: pd.DataFrame, hits: TimedLines,
           modes: pd.DataFrame, result: Declaration,
           others: Sequence[OtherDeclarer] = ()) -> pd.DataFrame:
    """The times the page steps to, in order, one row per time: ``t_s`` and ``kinds``
    (:data:`EVENT_KINDS` happening then, joined by ``", "``; another declarer's
    declaration is ``"declaration: LABEL"``, after the primary's)."""
    starts = hits.t_s[np.r_[True, np.isnan(hits.x_m[:-1])]] if len(hits.t_s) else []
    declared = [result.t_s] if result.declared else []
    parts = [(starts, "hit run"), (lcdps["t_last_s"], "LCDP"),
             (evaluations["t_eval_s"], "evaluation"), (modes["t0_s"].iloc[1:], "behaviour"),
             (declared, "declaration")]
    parts += [([o.declared["t_s"]], f"declaration: {o.label}") for o in others if o.declared]
    table = pd.concat([pd.DataFrame({"t_s": np.asarray(t, float), "kind": kind})
                       for t, kind in parts])
    table["order"] = table["kind"].map({kind: k for k, (_, kind) in enumerate(parts)})
    table = table.sort_values(["t_s", "order"], kind="stable")
    joined = table.groupby("t_s", sort=True)["kind"].agg(lambda k: ", ".join(dict.fromkeys(k)))
    return pd.DataFrame({"t_s": joined.index.to_numpy(float), "kinds": joined.to_numpy()})


def _rounded(values: np.ndarray, digits: int = COORD_DIGITS) -> list:
    return [None if not math.isfinite(v) else v
            for v in np.round(np.asarray(values, float), digits).tolist()]


def _columns(table: pd.DataFrame, digits: int | None = None) -> dict[str, list]:
    """``table`` as ``{column: values}``; floats exact (or to ``digits``), NaN as None."""
    out = {}
    for name in table.columns:
        values = table[name].to_numpy()
        if values.dtype.kind == "f":
            out[name] = (_rounded(values, digits) if digits is not None else
                         [None if not math.isfinite(v) else v for v in values.tolist()])
        elif values.dtype.kind == "b":
            out[name] = [bool(v) for v in values]
        elif values.dtype.kind in "iu":
            out[name] = [int(v) for v in values]
        else:
            out[name] = [v if not isinstance(v, np.generic) else v.item() for v in values]
    return out

