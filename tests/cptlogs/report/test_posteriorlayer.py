"""The replay's posterior layer: its byte levels by hand, which evaluations get a map,
and a map cropped and averaged in blocks as documented."""

import base64
import gzip
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission
from cptlogs.replay.declare import declare
from cptlogs.replay.likelihood import LikelihoodParams, posterior_maps
from cptlogs.replay.method import Streams
from cptlogs.report import posteriorlayer
from cptlogs.report.posteriorlayer import levels, posterior_layer, snapshot_rows

T0 = pd.Timestamp("2026-01-01T00:00:00Z")


def test_levels_are_one_byte_on_a_log_scale_over_six_decades():
    p = np.array([1.0, 0.1, 1e-6, 0.99e-6, 0.0, 10 ** -3.01])
    # 1 + round(254 (log10 p + 6) / 6): 255, 1 + round(211.67) = 213, 1, none, none,
    # 1 + round(126.58) = 128
    assert levels(p, 1.0).tolist() == [255, 213, 1, 0, 0, 128]


def drifting(n_s: float = 150.0) -> Mission:
    """A 10 Hz mission down a 1 m/s east flow, a hit every 2 s from 40 s on."""
    t = np.round(np.arange(0.0, n_s, 0.1), 1)
    at = pd.Series(T0 + pd.to_timedelta(t, unit="s"))
    hits = (t >= 40) & (np.round(t * 10) % 20 == 0)
    return Mission.build(
        "drift", chem=pd.DataFrame({"time": at, "value": np.where(hits, 1.0, 0.0)}),
        nav=pd.DataFrame({"time": at, "x_m": 30.0 + 0.1 * t, "y_m": np.sin(t / 5.0)}),
        flow=pd.DataFrame({"time": at, "east_mps": 1.0, "north_mps": 0.0}))


def test_many_evaluations_get_evenly_spaced_maps_with_the_declaring_one(monkeypatch):
    mission = drifting()
    result = declare(mission, LikelihoodParams(min_hits=2, obs_period_s=1.0))
    n = len(result.evaluations)
    assert snapshot_rows(result) == list(range(n))
    monkeypatch.setattr(posteriorlayer, "MAX_SNAPSHOTS", 5)
    rows = snapshot_rows(result)
    spaced = [round(k * (n - 1) / 3) for k in range(4)]  # 4 evenly spaced, first and last
    first = result.replayed.first
    assert first is not None and first not in spaced
    assert rows == sorted([*spaced, first])


def test_each_map_is_cropped_to_six_decades_and_averaged_in_blocks_beyond_its_share(
        monkeypatch):
    mission = drifting()
    params = LikelihoodParams(min_hits=2, obs_period_s=1.0)
    result = declare(mission, params)
    monkeypatch.setattr(posteriorlayer, "MAX_SNAPSHOTS", 2)
    monkeypatch.setattr(posteriorlayer, "POSTERIOR_CELLS", 2 * 40)
    layer = posterior_layer(mission, result)
    snaps = layer["snapshots"]
    data = gzip.decompress(base64.b64decode(layer["data"]))
    assert len(data) == sum(w * h for w, h in zip(snaps["w"], snaps["h"], strict=True))
    maps = dict(posterior_maps(Streams.of(mission, result.threshold), replace(
        params, threshold=result.threshold), snaps["evaluation"]))
    for k, row in enumerate(snaps["evaluation"]):
        p = maps[row]
        i, j = np.nonzero(p >= p.max() * 1e-6)
        crop = p[i.min():i.max() + 1, j.min():j.max() + 1]
        block = snaps["block"][k]
        assert snaps["w"][k] * snaps["h"][k] <= 40 < crop.size  # blocks: at most its share
        assert (snaps["w"][k], snaps["h"][k]) == tuple(-(-n // block) for n in crop.shape)
        assert block > 1
        smaller = [-(-n // (block - 1)) for n in crop.shape]
        assert smaller[0] * smaller[1] > 40  # the smallest block that does
        first = crop[:block, :block].mean()  # the south-west block, by hand
        got = data[snaps["offset"][k]]
        assert got == levels(np.array([first]), snaps["p_max"][k])[0]
        x_min_m = 30.0 - params.margin_m  # the track starts at x 30 m
        assert snaps["x_m"][k] == pytest.approx(x_min_m + params.cell_m * i.min())
