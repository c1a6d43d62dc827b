"""Twenty simulated missions, each exported as ``cptlogs sim run --export`` writes it (alog,
MCAP and CSV in turn) and appended to its file in random pieces cut anywhere, with random
pauses of the writer: watch's events equal ``declare`` on the finished file, every LCDP
and evaluation and the declaration, and its ``-o`` dataset equals ``ingest``'s byte for
byte.  A CSV folder is followed by windows (:mod:`cptlogs.watch.csvwindow`) once its
files have their first rows: several of its snapshots read only the files' ends.

The missions are short (400 s at most; the vehicle stops once it declares and is back)
and written in 6 pieces each, so that every mission is one quick test of its own."""

import pytest

from tests.cptlogs.watch.cases import FORMATS, SIM_OPTIONS, check_case, simulated_log

SEEDS = range(20, 40)
T_MAX_S = 400.0
CHUNKS = 6
SPEED = 20.0
"""The writer's pace: 20 times the mission's own (the fake clock's pauses)."""


@pytest.mark.parametrize("seed", SEEDS)
def test_a_simulated_mission_written_in_chunks_is_declared_live_as_declare_does(tmp_path, seed):
    fmt = FORMATS[seed % len(FORMATS)]
    log, vehicle = simulated_log(tmp_path, seed, fmt, T_MAX_S)
    duration_s = vehicle.t_s[-1]
    watched = check_case([log], tmp_path / "case", seed, CHUNKS, options=SIM_OPTIONS[fmt],
                         must_declare=False, mean_pause_s=duration_s / SPEED / CHUNKS)
    declarations = [e.doc for e in watched.reported if e.kind == "declaration"]
    assert len(declarations) == int(vehicle.declared)  # the vehicle's own, online
    if vehicle.declared:
        assert declarations[0]["t_s"] == pytest.approx(vehicle.decl_t_s, abs=1e-6)
        assert (declarations[0]["x_m"], declarations[0]["y_m"]) == pytest.approx(
            (vehicle.decl_x_m, vehicle.decl_y_m), abs=1e-6)
    assert any(e.kind == "lcdp" for e in watched.events[:watched.live])  # live, not at the end
    if fmt == "csv":
        assert watched.snapshots - watched.whole_ingests >= 3
