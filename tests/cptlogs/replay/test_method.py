"""The declarer interface: the registry, parameters from text and JSON, and the online
step giving the offline declaration."""

import dataclasses
import itertools

import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission, Source
from cptlogs.errors import ReplayError
from cptlogs.replay.declare import declare
from cptlogs.replay.method import COMMON_COLUMNS, Evaluations, Streams
from cptlogs.replay.methods import METHOD_MODULES, get_method, method_names, method_of, methods
from cptlogs.replay.online import continue_online, replay_online, start_online
from cptlogs.replay.siz import SizParams
from cptlogs.replay.upflow_cluster import ClusterParams


def test_registry():
    assert method_names()[:2] == ("siz_m", "upflow_cluster")
    assert get_method("siz_m").params is SizParams
    assert method_of(ClusterParams()) is get_method("upflow_cluster")
    with pytest.raises(ReplayError, match="unknown declaration method 'nope'; known methods: "
                                          "siz_m, upflow_cluster"):
        get_method("nope")
    with pytest.raises(ReplayError, match="not the parameters of a registered method"):
        method_of(object())
    assert set(methods()) == set(method_names())


def test_a_method_registered_under_another_name_is_a_bug(monkeypatch):
    monkeypatch.setitem(METHOD_MODULES, "siz_n", "cptlogs.replay.siz")
    with pytest.raises(ValueError, match=r"cptlogs\.replay\.siz defines method 'siz_m', "
                                         r"registered as 'siz_n'"):
        get_method("siz_n")


def test_parameters_from_text_and_json():
    siz = get_method("siz_m")
    p = siz.make_params({"eps_m": "3", "n_dec": "2", "estimate": "upflow", "threshold": "none"})
    assert p == SizParams(eps_m=3.0, n_dec=2, estimate="upflow", threshold=None)
    assert isinstance(p.eps_m, float)
    assert siz.make_params({"n_m": 8.0, "lam_s": 6}, base=p) == dataclasses.replace(
        p, n_m=8, lam_s=6.0)
    assert siz.params_json(p)["estimate"] == "upflow"


@pytest.mark.parametrize(("values", "match"), [
    ({"eps": "3"}, r"method siz_m: unknown parameter\(s\) eps; its parameters are eps_m, "),
    ({"n_dec": "2.5"}, "siz_m parameter n_dec must be a whole number, got '2.5'"),
    ({"eps_m": "wide"}, "siz_m parameter eps_m must be a number, got 'wide'"),
    ({"eps_m": "none"}, "siz_m parameter eps_m cannot be none"),
    ({"eps_m": True}, "siz_m parameter eps_m must be a number, got True"),
    ({"eps_m": "-1"}, "eps_m must be a positive number of metres"),
    ({"eps_m": "nan"}, "eps_m must be a positive number of metres"),
    ({"n_dec": "9"}, r"n_dec \(9\) must not exceed n_m"),
])
def test_bad_parameter_values(values, match):
    with pytest.raises(ReplayError, match=match):
        get_method("siz_m").make_params(values)


def test_declare_refuses_another_methods_parameters(five_lcdps):
    with pytest.raises(ReplayError, match="method siz_m takes SizParams parameters, got "
                                          "ClusterParams"):
        declare(five_lcdps, "siz_m", ClusterParams())


def test_an_evaluation_table_needs_the_common_columns():
    with pytest.raises(ValueError, match="lacks the columns"):
        Evaluations({"t_eval_s": np.array([1.0])})


def per_step_mission(seed: int) -> Mission:
    """100 Hz chem, nav and flow for 300 s: bursts of hits while closing on (20, 0) m in a
    flow meandering +-40 degrees about east (every sample logged, as the simulator does)."""
    rng = np.random.default_rng(seed)
    n = 30_000
    t_ns = np.arange(n, dtype=np.int64) * 10_000_000
    t = t_ns / 1e9
    hit = np.zeros(n, dtype=bool)
    start = 3.0
    while start < 295:
        hit[(t >= start) & (t < start + rng.uniform(0.3, 2.0))] = True
        start += rng.uniform(2.0, 12.0)
    times = pd.Series(pd.Timestamp("2026-01-01T00:00:00Z") + pd.to_timedelta(t_ns, unit="ns"))
    angle = np.radians(40 * np.sin(t / 17.0))
    return Mission.build(
        f"steps-{seed}", chem=pd.DataFrame({"time": times, "value": np.where(hit, 1.0, 0.05)}),
        nav=pd.DataFrame({"time": times, "x_m": 20 + 60 * (1 - t / 300) + rng.normal(0, 2, n),
                          "y_m": rng.normal(0, 2, n)}),
        flow=pd.DataFrame({"time": times, "east_mps": np.cos(angle), "north_mps": np.sin(angle)}),
        source=Source(lat=None, lon=None, x_m=20.0, y_m=0.0),
    )


@pytest.mark.parametrize("name", ["siz_m", "upflow_cluster"])
def test_the_online_step_gives_the_offline_evaluations(name):
    mission = per_step_mission(7)
    method = get_method(name)
    offline = declare(mission, name)
    streams = Streams.of(mission)
    online = replay_online(method, offline.params, streams)
    assert offline.declared and len(online) == offline.n_lcdps > offline.n_lcdps_seen
    assert list(online.columns[:4]) == list(COMMON_COLUMNS)
    for column in ("t_eval_s", "est_x_m", "est_y_m", "x_m", "y_m"):
        np.testing.assert_array_equal(online[column], offline.lcdps[column], err_msg=column)
    np.testing.assert_array_equal(online["declared"], offline.lcdps["declared"])


@pytest.mark.parametrize("name", ["siz_m", "upflow_cluster", "likelihood"])
def test_the_online_step_continued_piece_by_piece_gives_the_whole_replay(name):
    """A state carried from piece to piece (``cptlogs watch``), started too small for the
    samples to come, records every evaluation of one replay over all of them."""
    mission = per_step_mission(7)
    method = get_method(name)
    params = method.defaults()
    if name == "likelihood":
        params = method.make_params({"x_min_m": -10, "x_max_m": 100, "y_min_m": -20,
                                     "y_max_m": 20})
    streams = Streams.of(mission)
    whole = replay_online(method, params, streams)
    cuts = [0, 1, 2, 517, 518, 4000, len(streams.t_ns)]
    state = start_online(method, params, Streams(mission, streams.threshold,
                                                 streams.t_ns[:2], streams.value[:2],
                                                 streams.hit[:2]))
    for a, b in itertools.pairwise(cuts):
        piece = Streams(mission, streams.threshold, streams.t_ns[a:b], streams.value[a:b],
                        streams.hit[a:b])
        state = continue_online(method, params, state, piece)
    pieces = method.online_table(state)
    assert len(whole) > 3 and state.rows.shape[0] > 2
    pd.testing.assert_frame_equal(pieces, whole)


def test_the_online_replay_keeps_every_lcdp_of_irregular_samples():
    """Chem sampled in pairs 1 ms apart every 10 s, each pair a contact: one LCDP per pair
    but the last, far more than the rows sized from the 1 ms step (2)."""
    t_ns = np.sort(np.concatenate([np.arange(30) * 10**10, np.arange(30) * 10**10 + 10**6]))
    times = pd.Series(pd.Timestamp("2026-01-01T00:00:00Z") + pd.to_timedelta(t_ns, unit="ns"))
    mission = Mission.build(
        "pairs", chem=pd.DataFrame({"time": times, "value": np.ones(len(t_ns))}),
        nav=pd.DataFrame({"time": times, "x_m": t_ns / 1e9, "y_m": np.zeros(len(t_ns))}),
        flow=pd.DataFrame({"time": times, "east_mps": np.ones(len(t_ns)),
                           "north_mps": np.zeros(len(t_ns))}))
    online = replay_online(get_method("siz_m"), SizParams(), Streams.of(mission))
    assert online["t_last_s"].tolist() == [10.0 * k + 0.001 for k in range(29)]
