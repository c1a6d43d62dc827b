"""``export`` with force never replaces a log its mission was ingested from
(``cptlogs.export.sources``), whatever directory the ingest ran in."""

import shutil

import pytest

from cptlogs import Mission
from cptlogs.errors import OutputError
from cptlogs.export import export, write_mcap
from cptlogs.ingest import ingest
from tests.conftest import small_mission


@pytest.fixture
def logged(tmp_path, monkeypatch):
    """A mission ingested from ``logs/log.mcap`` given relative to ``tmp_path``."""
    (tmp_path / "logs").mkdir()
    log = write_mcap(small_mission(), tmp_path / "logs" / "log.mcap")
    monkeypatch.chdir(tmp_path)
    ingest(["logs/log.mcap"], tmp_path / "m")
    return Mission.open(tmp_path / "m"), log


def test_the_input_found_by_its_recorded_path_is_refused(logged):
    mission, log = logged
    with pytest.raises(OutputError, match=r"log.mcap holds the log 'logs/log.mcap' that "
                                          r"mission 'm1' was ingested from"):
        export(mission, "foxglove", log, force=True)


def test_from_another_directory_the_same_content_is_refused(logged, tmp_path, monkeypatch):
    mission, log = logged
    monkeypatch.chdir(tmp_path / "logs")  # 'logs/log.mcap' is not found from here
    before = log.read_bytes()
    with pytest.raises(OutputError, match="cptlogs never replaces a mission's input"):
        export(mission, "foxglove", log, force=True)
    assert log.read_bytes() == before


def test_a_copy_beside_the_recorded_input_may_be_replaced(logged, tmp_path):
    mission, log = logged
    copy = shutil.copy(log, tmp_path / "copy.mcap")
    assert export(mission, "foxglove", copy, force=True).read_bytes() != log.read_bytes()
