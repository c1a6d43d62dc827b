"""ROS bags through the CLI: the exporters' round trip to the vehicle's declaration (ROS 1 bag
and ROS 2 bag folder of the same run), force, damaged and garbage input."""

import json
import shutil
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cptlogs import Mission
from cptlogs.cli.main import cli
from cptlogs.errors import MissingExtraError, OutputError
from cptlogs.export import write_log
from cptlogs.export.bagwrite import write_bag, write_rosbag2
from cptlogs.ingest import ingest
from tests.conftest import assert_declares_as_online
from tests.cptlogs.ingest.test_rosbag2mcap import with_qos_flipped

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"
FAST = "t_max_s = 20.0\nspinup_s = 10.0\n"
PROFILES = ["--profile", "ros2-odometry", "--profile", "ros2-twist",
            "--profile", "ros2-fluorometer"]


@pytest.fixture(scope="module")
def duck(tmp_path_factory):
    """The duck sample (simulated seed 16) as a mission."""
    folder = tmp_path_factory.mktemp("duck")
    return ingest([SAMPLES / "duck_mission.mcap"], folder / "m").mission


@pytest.mark.parametrize("fmt, name", [("bag", "duck.bag"), ("rosbag2", "duck_ros2")])
def test_bag_export_replays_the_vehicle_declaration(tmp_path, duck, fmt, name):
    online = json.loads((SAMPLES / "duck_mission.online.json").read_text())
    path = write_log(duck, fmt, tmp_path / name)
    runner = CliRunner()
    res = runner.invoke(cli, ["ingest", str(path), *PROFILES, "-o", str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    mission = Mission.open(tmp_path / "m")
    assert mission.meta.provenance[0].format == "rosbag"
    assert all(p.complete for p in mission.meta.provenance)
    for stream in ("nav", "flow", "chem"):
        assert len(mission.table(stream)) == len(duck.table(stream)), stream
    assert mission.nav["heading_deg"].to_numpy() == pytest.approx(
        duck.nav["heading_deg"].to_numpy(), abs=1e-9)
    assert_declares_as_online(runner, tmp_path / "m", online)


def test_navsat_of_the_export_gives_the_lat_lon(tmp_path, duck):
    path = write_rosbag2(duck, tmp_path / "b", storage="mcap")
    res = CliRunner().invoke(cli, ["ingest", str(path), *PROFILES, "--profile", "ros2-navsat",
                                   "-o", str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    nav = Mission.open(tmp_path / "m").nav
    assert nav["lat"].to_numpy() == pytest.approx(duck.nav["lat"].to_numpy(), abs=1e-12)


@pytest.mark.parametrize("fmt, name", [("bag", "m.bag"), ("rosbag2", "m_ros2")])
def test_sim_run_exports_a_bag_and_force_replaces_only_its_own(tmp_path, fmt, name):
    params = tmp_path / "p.toml"
    params.write_text(FAST)
    path = tmp_path / name
    args = ["sim", "run", "--params", str(params), "-o", str(tmp_path / "m"),
            "--export", fmt, str(path)]
    runner = CliRunner()
    res = runner.invoke(cli, args)
    assert res.exit_code == 0, res.output
    res = runner.invoke(cli, ["ingest", str(path), *PROFILES, "-o", str(tmp_path / "back")])
    assert res.exit_code == 0, res.output
    assert len(Mission.open(tmp_path / "back").chem) == len(Mission.open(tmp_path / "m").chem)
    res = runner.invoke(cli, args)
    assert res.exit_code == 2 and "already exists" in res.output
    assert runner.invoke(cli, [*args, "--force"]).exit_code == 0


def test_force_never_replaces_a_foreign_bag(tmp_path, duck):
    foreign = tmp_path / "recorded.bag"
    write_bag(duck, foreign)
    data = foreign.read_bytes().replace(b"written by cptlogs export", b" " * 25)
    foreign.write_bytes(data)  # the same bag as a recorder would write it: no stamp
    with pytest.raises(OutputError, match="is not a ROS 1 bag written by cptlogs"):
        write_bag(duck, foreign, force=True)
    assert foreign.read_bytes() == data
    folder = write_rosbag2(duck, tmp_path / "rec")
    meta = folder / "metadata.yaml"
    meta.write_text(meta.read_text().replace("cptlogs.writer", "recorder"))
    with pytest.raises(OutputError, match="is not a ROS 2 bag folder"):
        write_rosbag2(duck, folder, force=True)
    assert "recorder" in meta.read_text()


def test_garbage_bag_exits_2_with_one_line(tmp_path):
    for name, data in (("noise.bag", bytes(range(256)) * 4), ("empty.bag", b"")):
        path = tmp_path / name
        path.write_bytes(data)
        res = CliRunner().invoke(cli, ["ingest", str(path), "-o", str(tmp_path / "m")])
        assert res.exit_code == 2, (name, res.output)
        assert "not a ROS 1 bag" in res.output and res.output.count("\n") == 1


def test_cut_short_bag_is_incomplete_and_strict_refuses(tmp_path, duck):
    path = write_bag(duck, tmp_path / "duck.bag")
    data = path.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: len(data) // 2])
    res = CliRunner().invoke(cli, ["ingest", str(cut), *PROFILES, "-o", str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    assert "read record by record" in res.output
    mission = Mission.open(tmp_path / "m")
    assert not mission.meta.provenance[0].complete
    assert 0 < len(mission.chem) < len(duck.chem)
    res = CliRunner().invoke(cli, ["ingest", str(cut), *PROFILES, "-o", str(tmp_path / "s"),
                                   "--strict"])
    assert res.exit_code == 2 and "damaged or cut short" in res.output


def test_formats_lists_rosbag():
    out = CliRunner().invoke(cli, ["formats"]).output
    assert "  rosbag " in out and "cptlogs[ros]" in out


def test_export_without_rosbags_names_the_extra(tmp_path, duck, monkeypatch):
    monkeypatch.setitem(sys.modules, "rosbags.typesys", None)
    for write in (write_bag, write_rosbag2):
        with pytest.raises(MissingExtraError, match=r"pip install 'cptlogs\[ros\]'"):
            write(duck, tmp_path / "out")
    assert not (tmp_path / "out").exists()


REAL = Path(__file__).resolve().parents[1] / "data" / "rosbags"


def assert_one_error_line(res, *words):
    """Exit 2 with the error as the last line, said once, and no traceback."""
    lines = res.output.strip().splitlines()
    assert res.exit_code == 2 and isinstance(res.exception, SystemExit), res.output
    assert lines[-1].startswith("cptlogs: error: ") and res.output.count("error:") == 1
    assert all(w in lines[-1] for w in words), lines[-1]


def test_ros_distro_chooses_the_standard_types_and_an_unknown_one_is_refused(tmp_path):
    from tests.cptlogs.ingest.test_rosbag2dir import float64_bag, without_definitions

    bag = without_definitions(float64_bag(tmp_path))
    res = CliRunner().invoke(cli, ["ingest", str(bag), "--profile", "ros2-fluorometer",
                                   "--ros-distro", "humble", "--dry-run"])
    assert res.exit_code == 0, res.output
    assert "standard std_msgs/msg/Float64 of ROS 2 humble" in res.output
    res = CliRunner().invoke(cli, ["ingest", str(bag), "--profile", "ros2-fluorometer",
                                   "--ros-distro", "rolling", "--dry-run"])
    assert res.exit_code == 2 and "'rolling' is not one of" in res.output


def test_a_type_no_distribution_has_names_the_flag(tmp_path):
    from tests.cptlogs.ingest.test_rosbag2dir import float64_bag, without_definitions

    bag = without_definitions(float64_bag(tmp_path))
    db = next(bag.glob("*.db3"))
    con = sqlite3.connect(db)
    con.execute("UPDATE topics SET type = 'my_msgs/msg/Fluor'")
    con.commit()
    con.close()
    res = CliRunner().invoke(cli, ["ingest", str(bag), "--profile", "ros2-fluorometer",
                                   "--dry-run"])
    assert_one_error_line(res, "ROS 2 lyrical has no standard type my_msgs/msg/Fluor",
                          "(--ros-distro)")


def test_the_real_bag_without_messages_is_one_line(tmp_path):
    path = shutil.copy(REAL / "ros1" / "no-messages.bag", tmp_path)
    res = CliRunner().invoke(cli, ["ingest", str(path), "-o", str(tmp_path / "m")])
    assert_one_error_line(res, "holds no message")


def test_a_truncated_db3_is_one_line_and_nothing_written(tmp_path):
    bag = shutil.copytree(REAL / "ros2" / "sqlite3-wbag", tmp_path / "wbag")
    db = bag / "wbag_2.db3"
    db.write_bytes(db.read_bytes()[:40_000])
    res = CliRunner().invoke(cli, ["ingest", str(bag), "--profile",
                                   str(REAL / "wbag-strings.toml"), "-o", str(tmp_path / "m")])
    assert_one_error_line(res, "cannot read this ROS 2 bag", "malformed")
    assert not (tmp_path / "m").exists()


def test_bit_flipped_turtlesim_bags_exit_0_or_one_line(tmp_path):
    data = (REAL / "ros1" / "example.bag").read_bytes()
    rng = np.random.default_rng(20261224)
    profile = str(REAL / "turtlesim.toml")
    outcomes = []
    for n, at in enumerate(rng.integers(0, len(data), 16)):
        flipped = bytearray(data)
        flipped[at] ^= 1 << int(rng.integers(8))
        path = tmp_path / f"flip{n}.bag"
        path.write_bytes(bytes(flipped))
        res = CliRunner().invoke(cli, ["ingest", str(path), "--profile", profile,
                                       "-o", str(tmp_path / f"m{n}")])
        if res.exit_code != 0:
            assert_one_error_line(res)
        outcomes.append(res.exit_code)
    assert set(outcomes) <= {0, 2}


def test_damaged_qos_of_a_topic_not_mapped_exits_0_and_strict_refuses(tmp_path):
    bag = with_qos_flipped(tmp_path, "/test_topic2")
    profile = str(REAL / "service-events-strings.toml")
    out = tmp_path / "m"
    res = CliRunner().invoke(cli, ["ingest", str(bag), "--profile", profile, "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "QoS metadata of /test_topic2 (not mapped) is damaged" in res.output
    assert CliRunner().invoke(cli, ["validate", str(out)]).exit_code == 0
    res = CliRunner().invoke(cli, ["ingest", str(bag), "--profile", profile, "--strict",
                                   "-o", str(tmp_path / "strict")])
    assert_one_error_line(res, "strict")
    assert not (tmp_path / "strict").exists()
