"""Clock alignment of the inputs: per-input time offsets, the declination override and
the refusal of inputs whose spans do not overlap (an 8.7-year merge of two real files)."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader
from mcap.records import Statistics

from cptlogs.dataset import Mission
from cptlogs.errors import DisjointInputsError, IngestError
from cptlogs.ingest import IngestResult, ingest
from cptlogs.ingest.clock import DISJOINT_TOLERANCE_S
from cptlogs.ingest.profile import parse_profile
from cptlogs.timefmt import NS_PER_S, series_ns

ROOT = Path(__file__).resolve().parents[3]
DUCK = ROOT / "data_samples" / "duck_mission.mcap"
SCI = ROOT / "data_samples" / "sci_mission"
PD0 = ROOT / "tests" / "data" / "adcp" / "winriver01.PD0"
T_NS = 1_700_000_000 * NS_PER_S


def nav_log(json_mcap, path: Path, start_s: float, seconds: int = 10) -> Path:
    """A 1 Hz nav log (x/y) of ``seconds`` samples starting ``start_s`` after T_NS."""
    first = T_NS + round(start_s * NS_PER_S)
    return json_mcap(path, [("/nav", first + i * NS_PER_S, {"x": float(i), "y": 0.0,
                                                             "heading": 10.0})
                            for i in range(seconds)])


def flow_log(json_mcap, path: Path, start_s: float, seconds: int = 10) -> Path:
    """A 1 Hz flow log (1 m/s toward north) starting ``start_s`` after T_NS."""
    first = T_NS + round(start_s * NS_PER_S)
    return json_mcap(path, [("/adcp", first + i * NS_PER_S, {"east": 0.0, "north": 1.0})
                            for i in range(seconds)])


def duck_statistics() -> tuple[Statistics, dict[str, int]]:
    """The duck sample's Statistics record and its messages per topic, read by the mcap
    library."""
    with open(DUCK, "rb") as f:
        summary = make_reader(f).get_summary()
    stats = summary.statistics
    return stats, {summary.channels[c].topic: n for c, n in stats.channel_message_counts.items()}


def utc(ns: int) -> str:
    return f"{np.datetime64(ns, 'ns')}Z"


def test_two_inputs_8_7_years_apart_are_refused_naming_both_spans():
    """duck_mission.mcap (2026-01-01) and winriver01.PD0 (2017-04-05): 8.7 years apart."""
    with pytest.raises(DisjointInputsError) as caught:
        ingest([DUCK, PD0], None)
    message = str(caught.value)
    stats, _ = duck_statistics()
    assert f"{PD0} (2017-04-05T12:09:44.640000000Z .. 2017-04-05T12:15:25.430000000Z" in message
    assert (f"{DUCK} ({utc(stats.message_start_time)} .. {utc(stats.message_end_time)}"
            in message)
    assert utc(stats.message_start_time) == "2026-01-01T00:00:00.000000000Z"
    assert "ends 8.7 years before" in message and "time offset" in message
    assert "allow disjoint inputs" in message and "--" not in message  # no CLI flag names


@pytest.fixture(scope="module")
def disjoint(tmp_path_factory) -> tuple[IngestResult, Path]:
    """The two inputs 8.7 years apart merged although disjoint, written (read once per module)."""
    out = tmp_path_factory.mktemp("disjoint") / "m"
    return ingest([DUCK, PD0], out, allow_disjoint=True), out


def test_allowed_disjoint_inputs_merge_and_a_time_offset_aligns_them(disjoint):
    merged = disjoint[0].mission
    assert merged.meta.t0_ns == pd.Timestamp("2017-04-05T12:09:44.64Z").value
    # 2026-01-01T00:00:00 minus 2017-04-05T12:09:44.64, by hand: 9 years to 2026-04-05 are
    # 3287 days (leap days 2020, 2024), less 94 days back to 2026-01-01 (31 + 28 + 31 + 4),
    # less 12:09:44.64 = 3193 * 86400 - 43784.64 s
    offset_s = 3193 * 86400 - 43784.64
    aligned = ingest([DUCK, PD0], None, time_offsets={"winriver01.PD0": offset_s}).mission
    shift_ns = series_ns(aligned.flow_profile["time"]) - series_ns(merged.flow_profile["time"])
    assert set(shift_ns) == {275831415_360000000}  # exact, no float rounding
    assert aligned.meta.t0_ns == pd.Timestamp("2026-01-01T00:00:00Z").value
    (pd0,) = [i for i in aligned.meta.ingest.inputs if i.format == "pd0"]
    assert pd0.time_offset_s == offset_s and pd0.streams["flow"].time_offset_s == offset_s
    assert pd0.streams["flow"].start_utc == "2026-01-01T00:00:00.000000000Z"


@pytest.mark.parametrize("how", ["input", "profile"])
def test_an_offset_is_added_exactly_on_the_clock_grid(how):
    """268864790.54 s * 1e9 in float is 32 ns over: times on a 10 ms grid left it."""
    plain = ingest([SCI], None).mission
    if how == "input":
        shifted = ingest([SCI], None, time_offsets={str(SCI): 268864790.54}).mission
    else:
        profile = parse_profile({"chem": {"time_offset_s": 268864790.54}}, "p")
        shifted = ingest([SCI], None, profile=profile).mission
    diff = series_ns(shifted.chem["time"]) - series_ns(plain.chem["time"])
    assert set(diff) == {268864790_540000000}
    assert (series_ns(shifted.chem["time"]) % 10_000_000 == 0).all()


def test_inputs_that_follow_one_another_within_the_tolerance_merge(tmp_path, json_mcap):
    first = nav_log(json_mcap, tmp_path / "a.mcap", 0.0)  # 0 .. 9 s
    gap = DISJOINT_TOLERANCE_S
    second = flow_log(json_mcap, tmp_path / "b.mcap", 9.0 + gap)  # starts 300 s after a ends
    mission = ingest([first, second], None).mission
    assert len(mission.nav) == 10 and len(mission.flow) == 10
    late = flow_log(json_mcap, tmp_path / "c.mcap", 9.0 + gap + 0.001)
    with pytest.raises(DisjointInputsError, match=r"a.mcap .* ends 5 min before .*c.mcap"):
        ingest([first, late], None)


def test_an_input_inside_a_long_one_is_compared_with_the_latest_end(tmp_path, json_mcap):
    """a spans 0..99 s, b 10..19 s, c starts at 110 s: c is 11 s after a, not 91 s after b."""
    a = nav_log(json_mcap, tmp_path / "a.mcap", 0.0, seconds=100)
    b = flow_log(json_mcap, tmp_path / "b.mcap", 10.0)
    c = flow_log(json_mcap, tmp_path / "c.mcap", 110.0 + DISJOINT_TOLERANCE_S - 12)
    assert len(ingest([a, b, c], None).mission.flow) == 20


def test_time_offsets_name_one_input(tmp_path, json_mcap):
    a = nav_log(json_mcap, tmp_path / "a.mcap", 0.0)
    (tmp_path / "sub").mkdir()
    b = nav_log(json_mcap, tmp_path / "sub" / "a.mcap", 0.0)
    with pytest.raises(IngestError, match=r"time offset for 'x.mcap' matches no input"):
        ingest([a], None, time_offsets={"x.mcap": 1.0})
    with pytest.raises(IngestError, match=r"time offset for 'a.mcap' matches 2 inputs"):
        ingest([a, b], None, time_offsets={"a.mcap": 1.0})
    with pytest.raises(IngestError, match=r"time offset for .*a.mcap time_offset_s = nan"):
        ingest([a], None, time_offsets={str(a): float("nan")})
    with pytest.raises(IngestError, match=r"1990-2100 UTC; check the time offset for that"):
        ingest([a], None, time_offsets={str(a): 1e10})
    mission = ingest([a, b], None, time_offsets={str(b): 3.5}, allow_disjoint=True).mission
    assert series_ns(mission.nav["time"])[-1] == T_NS + 9 * NS_PER_S + 3_500_000_000


def test_declination_turns_heading_and_flow_to_true_north(tmp_path, json_mcap):
    log = nav_log(json_mcap, tmp_path / "n.mcap", 0.0)
    flow = flow_log(json_mcap, tmp_path / "f.mcap", 0.0)
    mission = ingest([log, flow], None, declination_deg=-21.4).mission
    assert mission.nav["heading_deg"].to_numpy() == pytest.approx(np.full(10, 360 - 11.4))
    # 1 m/s toward magnetic north is toward 338.6 deg true: east = sin(-21.4 deg)
    assert mission.flow["east_mps"].to_numpy() == pytest.approx(
        np.full(10, np.sin(np.radians(-21.4))))
    profile = mission.meta.ingest.profile
    assert profile["nav"]["declination_deg"] == profile["flow"]["declination_deg"] == -21.4
    with pytest.raises(IngestError, match=re.escape("declination declination_deg = 200")):
        ingest([log], None, declination_deg=200)


def test_the_mission_keeps_what_ingest_did(disjoint):
    result, out = disjoint
    record = Mission.open(out).meta.ingest
    assert record == result.mission.meta.ingest
    mcap, pd0 = record.inputs
    assert (mcap.path, mcap.format, mcap.time_offset_s) == (str(DUCK), "mcap", 0.0)
    assert set(mcap.streams) == {"nav", "flow", "chem", "behavior"}
    assert mcap.streams["chem"].rows == duck_statistics()[1]["/fluorometer"]
    assert set(pd0.streams) == {"flow", "flow_profile"}  # its GPS nav is a fallback, unused
    assert pd0.streams["flow"].rows == 262
    notes = " ".join(pd0.notes)
    assert "GPS UTC minus ADCP clock: +14425.92 s" in notes
    assert "GPS course minus compass-frame course -21.4 deg" in notes
    assert "515 spike cells" in notes
    assert "ensembles: 262 in the file, 262 kept" in notes
    assert any("chem starts 8.7 years after the first stream" in n for n in record.notes)
    assert record.profile_name == "default"
    assert record.profile["flow"]["reference"] == "auto"
