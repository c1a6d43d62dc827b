"""The replay's posterior layer: the ``likelihood`` declarer's map at its evaluation times,
decimated so the report stays within its size budget (``docs/report.md``, *Interactive
replay*).

:func:`posterior_layer` takes the maps from the replay itself
(:func:`cptlogs.replay.likelihood.posterior_maps`, the same online step as the
evaluations) at up to :data:`MAX_SNAPSHOTS` evaluations, crops each to the cells within
:data:`DECADES` decades of its maximum, averages blocks of cells where a crop would be
larger than its share of :data:`POSTERIOR_CELLS`, and writes each cell as one byte on a
log scale (:func:`levels`), all maps gzipped and base64-encoded in one string.
"""

import base64
import gzip
import math
from typing import Any

import numpy as np

from cptlogs.dataset import Mission
from cptlogs.replay.declare import Declaration
from cptlogs.replay.likelihood import grid_bounds, posterior_maps
from cptlogs.replay.method import Streams

MAX_SNAPSHOTS = 120
"""Evaluations with a map at most: all of them up to this many, else this many evenly
spaced by index, the first, the declaring one and the last among them."""
POSTERIOR_CELLS = 2_000_000
"""Cells of all maps together at most (one byte each before compression)."""
DECADES = 6.0
"""Cells below the map's maximum by more than this many decades are left out (drawn as
nothing), and the rest are written on a log scale over these decades."""
TOP_LEVEL = 255
"""Level of a cell at the map's maximum; level 1 is :data:`DECADES` below it, 0 none."""


def snapshot_rows(result: Declaration) -> list[int]:
    """The evaluations (0-based) that get a map (:data:`MAX_SNAPSHOTS`)."""
    n = len(result.evaluations)
    if n <= MAX_SNAPSHOTS:
        return list(range(n))
    rows = set(np.round(np.linspace(0, n - 1, MAX_SNAPSHOTS - 1)).astype(int).tolist())
    first = result.replayed.first
    return sorted(rows | ({first} if first is not None else set()))


def levels(p: np.ndarray, p_max: float) -> np.ndarray:
    """``p`` (probabilities, ``p_max`` their maximum) as bytes: 0 below ``p_max`` x
    10^-:data:`DECADES`, else ``1 + round(254 (log10(p / p_max) + DECADES) / DECADES)``;
    a level ``k >= 1`` stands for ``log10(p / p_max) = (k - 1) DECADES / 254 - DECADES``,
    within half a step (``DECADES / 508`` decades, 2.8 %) of the map's value."""
    with np.errstate(divide="ignore"):
        v = np.log10(p / p_max)
    out = np.zeros(p.shape, dtype=np.uint8)
    ok = v >= -DECADES
    out[ok] = 1 + np.round((v[ok] + DECADES) / DECADES * (TOP_LEVEL - 1)).astype(np.uint8)
    return out


def posterior_layer(mission: Mission, result: Declaration) -> dict[str, Any] | None:
    """The posterior layer of a ``likelihood`` replay ``result`` of ``mission`` (``None``
    for another method or without an evaluation): ``snapshots`` (per map: the
    ``evaluation`` index, ``t_eval_s``, the crop's lower-left corner ``x_m``, ``y_m``
    and size ``dw_m``, ``dh_m`` (m), its cells ``w`` x ``h``, ``block`` (cells averaged
    per side), ``p_max`` (the largest value, probability per cell) and ``offset`` into
    the bytes), ``data`` (every map's levels, rows from south to north, gzipped, base64)
    and ``decades``."""
    if result.method.name != "likelihood" or len(result.evaluations) == 0:
        return None
    streams = Streams.of(mission, result.threshold)
    x0, y0, cell = grid_bounds(streams, result.params)
    rows = snapshot_rows(result)
    share = max(POSTERIOR_CELLS // len(rows), 1)
    t_eval = result.evaluations["t_eval_s"].to_numpy(float)
    snapshots, chunks, offset = [], [], 0
    for row, p in posterior_maps(streams, result.params, rows):
        crop = _crop(p)
        if crop is None:
            continue
        (i0, j0), cells = crop
        block = _block(cells.shape, share)
        cells = _averaged(cells, block)
        p_max = float(cells.max())
        data = levels(cells, p_max).T.copy()  # rows along y, from the south
        snapshots.append({
            "evaluation": row, "t_eval_s": float(t_eval[row]),
            "x_m": x0 + i0 * cell, "y_m": y0 + j0 * cell,
            "dw_m": cells.shape[0] * block * cell, "dh_m": cells.shape[1] * block * cell,
            "w": cells.shape[0], "h": cells.shape[1], "block": block, "p_max": p_max,
            "offset": offset})
        chunks.append(data.tobytes())
        offset += data.size
    packed = base64.b64encode(gzip.compress(b"".join(chunks), 9, mtime=0)).decode("ascii")
    return {"decades": DECADES, "top_level": TOP_LEVEL, "cell_m": cell,
            "snapshots": {k: [s[k] for s in snapshots] for k in
                          ("evaluation", "t_eval_s", "x_m", "y_m", "dw_m", "dh_m", "w", "h",
                           "block", "p_max", "offset")},
            "data": packed}


def _crop(p: np.ndarray) -> tuple[tuple[int, int], np.ndarray] | None:
    """The smallest box of ``p`` holding every cell within :data:`DECADES` of its maximum."""
    p_max = p.max()
    if not p_max > 0:
        return None
    i, j = np.nonzero(p >= p_max * 10 ** -DECADES)
    return (int(i.min()), int(j.min())), p[i.min():i.max() + 1, j.min():j.max() + 1]


def _block(shape: tuple[int, int], cells: int) -> int:
    """The smallest block side (cells) that leaves at most ``cells`` blocks."""
    k = 1
    while math.ceil(shape[0] / k) * math.ceil(shape[1] / k) > cells:
        k += 1
    return k


def _averaged(p: np.ndarray, k: int) -> np.ndarray:
    """The mean of each ``k`` x ``k`` block of ``p`` (the edge blocks over their own cells)."""
    if k == 1:
        return p
    nx, ny = (math.ceil(n / k) for n in p.shape)
    padded = np.full((nx * k, ny * k), np.nan)
    padded[:p.shape[0], :p.shape[1]] = p
    return np.nanmean(padded.reshape(nx, k, ny, k), axis=(1, 3))
