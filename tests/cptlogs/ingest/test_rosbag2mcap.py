"""A ROS 2 MCAP bag whose QoS metadata is damaged: a note when only topics not mapped are
hit, an error when a mapped one is or when the file has other damage.

Each case is a copy of the real ``mcap-service-events`` bag with one bit flipped in the
``offered_qos_profiles`` YAML of a channel record of its summary section (the copy rosbags
reads), ``history: 3`` becoming ``history; 3``.  The rows read are checked against the
``mcap`` library's reading of the same copy (which parses no QoS) and against the intact
bag.
"""

import re
import shutil
import struct
from pathlib import Path

import pytest
from mcap.reader import make_reader

from cptlogs.errors import IngestError
from cptlogs.ingest import ingest
from cptlogs.ingest.rosbag2mcap import damaged_qos

DATA = Path(__file__).resolve().parents[2] / "data" / "rosbags"
BAG = DATA / "ros2" / "mcap-service-events"
STORAGE = "bag_with_topics_and_service_events.mcap"
PROFILE = DATA / "service-events-strings.toml"  # maps /test_topic1 as the behaviour log
FOOTER_BYTES = 9 + 20 + 8  # the footer record and the closing magic


def summary_start(data: bytes) -> int:
    """Where the summary section starts, from the footer record (MCAP specification)."""
    return struct.unpack_from("<Q", data, len(data) - FOOTER_BYTES + 9)[0]


def with_qos_flipped(tmp_path: Path, topic: str) -> Path:
    """A copy of the bag with a bit flipped in ``topic``'s QoS YAML in the summary section."""
    copy = tmp_path / "bag"
    shutil.copytree(BAG, copy)
    data = bytearray((copy / STORAGE).read_bytes())
    start = summary_start(data)
    at = [m.start() for m in re.finditer(re.escape(topic.encode()), data) if m.start() > start]
    assert len(at) == 1, at
    colon = data.index(b"history: 3", at[0]) + len(b"history")
    data[colon] ^= 0x01
    (copy / STORAGE).write_bytes(bytes(data))
    return copy


def library_times(folder: Path, topic: str) -> list[int]:
    with open(folder / STORAGE, "rb") as f:
        return [m.log_time for _, _, m in make_reader(f).iter_messages(topics=[topic])]


@pytest.mark.parametrize("topic", ["/test_topic2", "/test_service1/_service_event"])
def test_damaged_qos_of_a_topic_not_mapped_is_a_note(tmp_path, topic):
    bag = with_qos_flipped(tmp_path, topic)
    assert list(damaged_qos(bag / STORAGE)) == [topic]
    result = ingest(bag, None, profile=PROFILE)
    behavior = result.mission.behavior
    assert behavior["time"].astype("int64").tolist() == library_times(bag, "/test_topic1")
    intact = ingest(BAG, None, profile=PROFILE).mission.behavior
    assert behavior.equals(intact)
    (note,) = [n for n in result.notes if "QoS" in n]
    assert f"the QoS metadata of {topic} (not mapped) is damaged" in note
    assert result.mission.meta.provenance[0].complete is False
    with pytest.raises(IngestError, match="strict"):
        ingest(bag, None, profile=PROFILE, strict=True)


def test_the_intact_bag_has_no_damaged_qos():
    assert damaged_qos(BAG / STORAGE) == {}


def test_damaged_qos_of_the_mapped_topic_is_an_error(tmp_path):
    bag = with_qos_flipped(tmp_path, "/test_topic1")
    with pytest.raises(IngestError, match="QoS metadata of topic /test_topic1, which the "
                                          "profile maps, is damaged"):
        ingest(bag, None, profile=PROFILE)


def test_other_damage_leaves_rosbags_error(tmp_path):
    """The QoS flip and an unknown opcode (0x4C) in place of the metadata record (0x0C)
    after the header record: the scanner finds damage, so rosbags' error stands."""
    bag = with_qos_flipped(tmp_path, "/test_topic2")
    data = bytearray((bag / STORAGE).read_bytes())
    header_length = struct.unpack_from("<Q", data, 8 + 1)[0]
    second = 8 + 9 + header_length  # after the magic and the header record
    assert data[8] == 0x01 and data[second] == 0x0C
    data[second] ^= 0x40
    (bag / STORAGE).write_bytes(bytes(data))
    with pytest.raises(IngestError, match=r"cannot read this ROS 2 bag .*Could not load YAML"):
        ingest(bag, None, profile=PROFILE)
