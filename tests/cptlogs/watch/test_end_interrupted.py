"""A Ctrl-C during the end (``Watch.finish``) is not caught: it leaves the watch with the
outputs whole or absent, and ``Watch.result`` says whether the final ingest was done."""

import os
import shutil

import pytest

from cptlogs.dataset import Mission
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.test_session import DUCK, FakeClock


def test_a_ctrl_c_while_the_final_ingest_writes_leaves_no_dataset(tmp_path, monkeypatch):
    log = shutil.copy(DUCK, tmp_path / "duck.mcap")
    write_files = Mission.write_files
    written = []

    def interrupted(self, folder, checked=False):
        write_files(self, folder, checked)  # the whole dataset, in its temporary directory
        written.append(sorted(os.listdir(folder)))
        raise KeyboardInterrupt

    monkeypatch.setattr(Mission, "write_files", interrupted)
    events = []
    with Watch([log], events.append, output=tmp_path / "m", params=WatchParams(idle_s=2.0),
               clock=FakeClock()) as watch:
        with pytest.raises(KeyboardInterrupt):
            watch.run(sleep=lambda seconds: None)
        assert watch.result is None
    assert "mission.json" in written[0]  # it was complete, but never renamed into place
    assert sorted(os.listdir(tmp_path)) == ["duck.mcap"]  # no m, no temporary, no journal
    assert any(e.kind == "lcdp" for e in events) and not any(e.kind == "end" for e in events)
