"""ROS 2 bag folders: a write-ahead log read without touching the input, the counts of
metadata.yaml against the storage, bags storing no definitions (the distribution's
standard types), definitions parsed only for mapped topics, damaged storage."""

import hashlib
import shutil
import sqlite3
from dataclasses import replace
from pathlib import Path

import pytest
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from ruamel.yaml import YAML

from cptlogs.errors import IngestError
from cptlogs.ingest import ingest
from cptlogs.ingest.profile import parse_profile, resolve_profile
from cptlogs.ingest.rosbag import RosbagReader
from tests.cptlogs.ingest.test_rosbag import CASES, N, stamp_ns, write_bag

REAL = Path(__file__).resolve().parents[2] / "data" / "rosbags" / "ros2"
FLUOR = "ros2-fluorometer"


def float64_bag(tmp_path: Path, n: int = N) -> Path:
    _, topic, msgtype, make = CASES["float64"]
    return write_bag("ros2", tmp_path / "b", topic, msgtype, make, n)


def read(path: Path, profile="ros2-fluorometer", distro: str | None = None):
    profile = resolve_profile(profile) if isinstance(profile, str) else profile
    return RosbagReader().read(path, replace(profile, ros_distro=distro), None)


def hashes(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir()}


def rows_seen_immutable(db: Path) -> int:
    con = sqlite3.connect(f"file:{db}?immutable=1", uri=True)
    try:
        return con.execute("SELECT count(*) FROM messages").fetchone()[0]
    finally:
        con.close()


def killed_with_wal(tmp_path: Path) -> Path:
    """A bag whose last two messages are only in the write-ahead log: its files copied
    while the writing connection is still open, as a killed recorder leaves them."""
    bag = float64_bag(tmp_path)
    db = next(bag.glob("*.db3"))
    con = sqlite3.connect(db)
    rows = con.execute("SELECT * FROM messages ORDER BY id").fetchall()
    con.execute("DELETE FROM messages WHERE id > 2")
    con.commit()
    con.execute("PRAGMA journal_mode=WAL")
    con.execute("PRAGMA wal_autocheckpoint=0")
    con.executemany("INSERT INTO messages VALUES (?, ?, ?, ?)", rows[2:])
    con.commit()
    frozen = tmp_path / "killed"
    frozen.mkdir()
    for f in bag.iterdir():
        shutil.copy(f, frozen / f.name)
    con.close()
    return frozen


def test_messages_only_in_the_wal_are_read_and_no_byte_of_the_input_changes(tmp_path):
    bag = killed_with_wal(tmp_path)
    db = next(bag.glob("*.db3"))
    assert (bag / f"{db.name}-wal").stat().st_size > 0
    assert rows_seen_immutable(db) == 2  # the other two are in the log
    before = hashes(bag)
    data = read(bag)
    assert data.streams["chem"]["value"].tolist() == [0.1 * i for i in range(N)]
    assert any("write-ahead log" in n and "input unchanged" in n for n in data.notes)
    assert data.provenance[0].complete
    assert [Path(p.file).name for p in data.provenance] == ["metadata.yaml", db.name,
                                                            f"{db.name}-wal"]
    assert hashes(bag) == before  # same files, same bytes: no checkpoint, no new -shm


def test_the_real_talker_bag_has_an_empty_wal_and_all_its_rows_in_the_database(tmp_path):
    bag = shutil.copytree(REAL / "sqlite3-talker", tmp_path / "talker")
    assert (bag / "talker.db3-wal").stat().st_size == 0
    assert rows_seen_immutable(bag / "talker.db3") == 20
    before = hashes(bag)
    profile = parse_profile({"chem": {"topic": "/rosout", "value": "line"}}, "p")
    data = read(bag, profile)
    assert len(data.streams["chem"]) == 10
    assert not any("write-ahead" in n for n in data.notes)
    (note,) = data.notes  # the stored Log definition is a placeholder ('uint8 level')
    assert "rcl_interfaces/msg/Log does not fit its messages" in note
    assert "ROS 2 lyrical, the distribution assumed" in note
    assert hashes(bag) == before


def stated(bag: Path, count: int) -> None:
    """Make ``bag``'s metadata.yaml state ``count`` messages on its topic."""
    yaml = YAML(typ="safe")
    meta = bag / "metadata.yaml"
    doc = yaml.load(meta.read_text())
    doc["rosbag2_bagfile_information"]["topics_with_message_count"][0]["message_count"] = count
    with open(meta, "w") as f:
        yaml.dump(doc, f)


def test_fewer_messages_stored_than_stated_is_a_note_and_incomplete(tmp_path):
    bag = float64_bag(tmp_path)
    stated(bag, N + 2)
    data = read(bag)
    assert len(data.streams["chem"]) == N
    assert any(f"states {N + 2} messages, its storage holds {N}; {N} read (2 missing)" in n
               for n in data.notes)
    assert not data.provenance[0].complete
    with pytest.raises(IngestError, match="strict reading refuses"):
        ingest([bag], None, profile=FLUOR, strict=True)


def test_more_messages_stored_than_stated_is_a_note_only(tmp_path):
    bag = float64_bag(tmp_path)
    stated(bag, N - 1)
    data = read(bag)
    assert len(data.streams["chem"]) == N
    assert any(f"states {N - 1} messages, its storage holds {N}" in n for n in data.notes)
    assert data.provenance[0].complete


def without_definitions(bag: Path) -> Path:
    """``bag`` as a recorder before rosbag2 schema 4 wrote it: no definitions stored."""
    db = next(bag.glob("*.db3"))
    con = sqlite3.connect(db)
    con.execute("DROP TABLE message_definitions")
    con.execute("DROP TABLE schema")
    con.commit()
    con.close()
    return bag


def test_a_bag_storing_no_definitions_is_decoded_with_the_distribution_named(tmp_path):
    bag = without_definitions(float64_bag(tmp_path))
    data = read(bag)
    assert data.streams["chem"]["value"].tolist() == [0.1 * i for i in range(N)]
    (note,) = data.notes
    assert "stores no definition of std_msgs/msg/Float64" in note
    assert "ROS 2 lyrical, the distribution assumed" in note
    assert "ROS 2 humble, the distribution given" in read(bag, distro="humble").notes[0]
    result = ingest([bag], None, profile=FLUOR, ros_distro="jazzy")
    assert any("ROS 2 jazzy" in n for n in result.notes)
    assert len(result.mission.chem) == N


def test_a_type_the_distribution_lacks_is_an_error_naming_the_distribution(tmp_path):
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg("float64 ppb", "my_msgs/msg/Fluor"))
    bag = tmp_path / "b"
    with Writer(bag, version=9) as writer:
        conn = writer.add_connection("/fluor", "my_msgs/msg/Fluor", typestore=store)
        for i in range(N):
            msg = store.types["my_msgs/msg/Fluor"](ppb=float(i))
            writer.write(conn, stamp_ns(i), store.serialize_cdr(msg, "my_msgs/msg/Fluor"))
    profile = parse_profile({"chem": {"topic": "/fluor", "value": "ppb"}}, "p")
    assert read(bag, profile).streams["chem"]["value"].tolist() == [0.0, 1.0, 2.0, 3.0]
    without_definitions(bag)
    with pytest.raises(IngestError, match="stores no definition of my_msgs/msg/Fluor; ROS 2 "
                                          "lyrical has no standard type") as err:
        read(bag, profile)
    assert err.value.option == "ros_distro"


def test_an_unknown_distribution_is_an_error_naming_the_parameter(tmp_path):
    with pytest.raises(IngestError, match="ROS 2 distribution 'rolling' is unknown") as err:
        ingest([float64_bag(tmp_path)], None, profile=FLUOR, ros_distro="rolling")
    assert err.value.option == "ros_distro"


def test_only_the_mapped_topics_definitions_are_parsed(tmp_path):
    bag = shutil.copytree(REAL / "mcap-service-events", tmp_path / "events")
    strings = parse_profile({"behavior": {"topic": "/test_topic1", "mode": "string_value"}}, "p")
    data = read(bag, strings)
    assert len(data.streams["behavior"]) == 1
    assert not data.notes
    event = parse_profile({"behavior": {"topic": "/test_service1/_service_event",
                                        "mode": "info.event_type"}}, "p")
    with pytest.raises(IngestError, match="the bag's definition of test_msgs/srv/BasicTypes_Event "
                                          "does not parse") as err:
        read(bag, event)
    message = str(err.value)
    assert "\n" not in message and len(message) < 600  # not the whole .srv text


@pytest.mark.parametrize("cut", [0.5, 0.9])
def test_a_truncated_db3_is_one_error(tmp_path, cut):
    bag = float64_bag(tmp_path, n=400)
    db = next(bag.glob("*.db3"))
    data = db.read_bytes()
    db.write_bytes(data[:int(len(data) * cut)])
    with pytest.raises(IngestError, match=r"cannot read this ROS 2 bag .*malformed"):
        read(bag)


def test_a_split_bag_of_the_real_wbag_reads_every_file(tmp_path):
    bag = shutil.copytree(REAL / "sqlite3-wbag", tmp_path / "wbag")
    profile = parse_profile({"behavior": {"topic": "AAA", "mode": "data"}}, "p")
    data = read(bag, profile)
    assert len(data.streams["behavior"]) == 804  # metadata.yaml's count of AAA
    assert data.streams["behavior"]["mode"].iloc[0].startswith("Hello, world!")


@pytest.mark.parametrize("plugin", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
@pytest.mark.parametrize("mode", [CompressionMode.FILE, CompressionMode.MESSAGE])
def test_zstd_compressed_bags_are_read_through_rosbags_folder_reader(tmp_path, plugin, mode):
    _, topic, msgtype, make = CASES["float64"]
    store = get_typestore(Stores.ROS2_HUMBLE)
    writer = Writer(tmp_path / "b", version=9, storage_plugin=plugin)
    writer.set_compression(mode, CompressionFormat.ZSTD)
    with writer:
        conn = writer.add_connection(topic, msgtype, typestore=store)
        for i in range(N):
            writer.write(conn, stamp_ns(i), store.serialize_cdr(make(store, i), msgtype))
    data = read(tmp_path / "b")
    assert data.streams["chem"]["value"].tolist() == [0.1 * i for i in range(N)]
    names = [Path(p.file).name for p in data.provenance]
    assert names[0] == "metadata.yaml" and len(names) == 2  # and the compressed storage
    assert data.provenance[0].messages == N
