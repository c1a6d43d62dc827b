"""The Python API takes what the command line takes: profile paths and names, (lat, lon)."""

from pathlib import Path

import numpy as np
import pytest

from cptlogs.dataset import Mission, Origin, as_origin
from cptlogs.dataset.summary import ingest_lines
from cptlogs.errors import IngestError, OriginError, ProfileError
from cptlogs.export import write_csv
from cptlogs.ingest import Profile, as_profile, ingest
from cptlogs.ingest.profile import resolve_profile
from tests.conftest import small_mission


@pytest.mark.parametrize("value", [(36.5, -75.25), [36.5, -75.25], "36.5,-75.25",
                                   " 36.5 , -75.25 ", Origin(36.5, -75.25),
                                   np.array([36.5, -75.25])])
def test_origin_forms(value):
    assert as_origin(value) == Origin(36.5, -75.25)


@pytest.mark.parametrize(("value", "match"), [
    ((36.0,), "origin \\(36.0,\\): expected LAT,LON"),
    ((1, 2, 3), "expected LAT,LON"),
    ("36.0", "expected LAT,LON"),
    ("a,b", "expected LAT,LON"),
    ((True, 2.0), "expected LAT,LON"),
    ((None, 2.0), "expected LAT,LON"),
    ((91.0, 0.0), "latitude 91.0 is not in \\[-90, 90\\]"),
    ((0.0, float("nan")), "longitude nan is not in"),
    ("inf,0", "latitude inf"),
    (36.0, "origin 36.0: expected \\(lat, lon\\)"),
    ({"lat": 1, "lon": 2}, "expected \\(lat, lon\\)"),
])
def test_bad_origin_names_the_argument(value, match):
    with pytest.raises(OriginError, match=match):
        as_origin(value)


def test_profile_forms(tmp_path):
    toml = tmp_path / "p.toml"
    toml.write_text('[mission]\nmission_id = "from-file"\n')
    assert as_profile(None) == Profile()
    assert as_profile(toml).mission == {"mission_id": "from-file"}
    assert as_profile(str(toml)).mission == {"mission_id": "from-file"}
    assert as_profile("moos-nav") == resolve_profile("moos-nav")
    both = as_profile(["moos-nav", toml])
    assert both.mission["mission_id"] == "from-file"
    assert both.nav == resolve_profile("moos-nav").nav


@pytest.mark.parametrize("value", [3, b"moos-nav", ["moos-nav", 4], {"nav": {}}])
def test_bad_profile_names_the_argument(value):
    with pytest.raises(ProfileError, match=r"^profile .*: expected a Profile"):
        as_profile(value)


def test_ingest_takes_a_profile_path_and_an_origin_tuple(tmp_path):
    logs = write_csv(small_mission(origin=None).with_meta(source=None), tmp_path / "csv")
    toml = tmp_path / "p.toml"
    toml.write_text('[mission]\nmission_id = "named-by-profile"\n')
    result = ingest([logs], None, profile=str(toml), origin=(36.0, -75.0))
    assert result.mission.meta.mission_id == "named-by-profile"
    assert result.mission.meta.origin == Origin(36.0, -75.0)
    with pytest.raises(OriginError, match="origin"):
        ingest([logs], None, origin=(36.0,))



def test_ingest_takes_one_str_or_path_as_its_only_input(tmp_path):
    logs = write_csv(small_mission(), tmp_path / "csv")
    listed = ingest([logs], None).mission
    for one in (logs, str(logs)):
        mission = ingest(one, None).mission
        assert mission.meta.mission_id == listed.meta.mission_id
        assert mission.nav.equals(listed.nav)


@pytest.mark.parametrize("value", [3, b"/tmp/x", [Path("a"), 4], {"a": 1}, None])
def test_bad_inputs_name_the_argument(value):
    with pytest.raises(IngestError, match=r"^inputs .*: expected a path \(str or Path\)"):
        ingest(value, None)


def test_the_profile_name_info_prints_is_accepted(tmp_path):
    logs = write_csv(small_mission(), tmp_path / "csv")
    result = ingest(logs, tmp_path / "m")
    record = Mission.open(tmp_path / "m").meta.ingest
    printed = [line for line in ingest_lines(record) if line.startswith("ingest ")]
    assert printed == ["ingest     profile default"]
    assert as_profile("default") == Profile()
    again = ingest(logs, None, profile="default")
    assert again.mission.nav.equals(result.mission.nav)
    assert again.mission.meta.ingest.profile_name == "default"
