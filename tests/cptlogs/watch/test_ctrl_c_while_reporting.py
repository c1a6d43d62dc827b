"""A Ctrl-C that arrives while a poll prints its events: the events printed by the end
are still every one ``declare`` gives on the finished file.

The interrupt is raised by the ``emit`` that printed the fourth LCDP's line, as a
SIGINT landing right after that line would be (the duck sample, whole, is read in one
poll, which has all seven LCDPs, their evaluations and the declaration to print)."""

import shutil
from pathlib import Path

from cptlogs.ingest import ingest
from cptlogs.watch.session import Watch
from tests.cptlogs.watch.cases import FakeClock, assert_declare_equal

DUCK = Path(__file__).parents[3] / "data_samples" / "duck_mission.mcap"


def test_a_ctrl_c_between_two_event_lines_loses_no_event(tmp_path):
    live = tmp_path / DUCK.name
    shutil.copy(DUCK, live)
    printed = []

    def emit(event):
        printed.append(event)
        if event.kind == "lcdp" and sum(e.kind == "lcdp" for e in printed) == 4:
            raise KeyboardInterrupt

    with Watch([live], emit, clock=FakeClock()) as watch:
        watch.run(sleep=lambda seconds: None)
    assert printed[-1].kind == "end" and printed[-1].doc["reason"] == "interrupted"
    assert not any(e.kind == "revised" for e in printed)
    assert_declare_equal(printed, ingest(live, None).mission)
