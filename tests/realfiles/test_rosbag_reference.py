"""The contract for bags: every real ROS bag read as its own storage and counts say.

For each ROS 1 bag and ROS 2 bag folder of the corpus, and each topic its profile maps,
the reader returns as many rows as the bag itself holds and states: a ROS 1 bag's index
counts (as rosbags reads them), a ROS 2 folder's ``metadata.yaml`` and its storage
(SQLite rows counted with the standard library; MCAP Statistics read with the ``mcap``
library).  The rows come in the bag's order, at the bag's record times, with the values
rosbags' deserialiser gives for the same raw bytes, and no byte of the input changes.
A bag holding no message at all is refused.
"""

import hashlib
import math
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from corpus import Entry, of_kind
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from ruamel.yaml import YAML

from cptlogs.errors import IngestError
from cptlogs.ingest.profile import as_profile
from cptlogs.ingest.rosbag import RosbagReader

BAGS = of_kind("rosbag")
STANDARD = get_typestore(Stores.ROS2_LYRICAL)
"""The types a ROS 2 bag that stores none (or a broken one) is decoded with by default."""
COLUMNS = {"x": "x_m", "y": "y_m", "heading": "heading_deg", "value": "value",
           "mode": "mode"}
"""The dataset column of each role these bags' profiles map."""


def profile_of(entry: Entry):
    """The profile ``entry``'s ``--profile`` options name (combined, later ones win)."""
    return as_profile(list(entry.profiles))


def tree_hashes(root: Path) -> dict[str, str]:
    """Every file under ``root`` with the SHA-256 of its bytes."""
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def ros1_reference(path: Path, topic: str) -> tuple[int, list[int], list[object]]:
    """The index count of ``topic``, and its record times and messages as rosbags reads them."""
    with AnyReader([path]) as reader:
        count = reader.topics[topic].msgcount if topic in reader.topics else 0
        conns = [c for c in reader.connections if c.topic == topic]
        rows = [(t, reader.deserialize(raw, c.msgtype))
                for c, t, raw in reader.messages(connections=conns)] if conns else []
    return count, [t for t, _ in rows], [m for _, m in rows]


def stated_counts(folder: Path) -> tuple[dict, dict[str, int]]:
    """``metadata.yaml``'s bag information and its message count per topic."""
    info = YAML(typ="safe").load((folder / "metadata.yaml").read_text())
    info = info["rosbag2_bagfile_information"]
    counts: dict[str, int] = {}
    for t in info["topics_with_message_count"]:
        name = t["topic_metadata"]["name"]
        counts[name] = counts.get(name, 0) + t["message_count"]
    return info, counts


def sqlite_rows(folder: Path, files: list[str], topic: str) -> tuple[int, list, str, str]:
    """Row count, (time, raw) rows in order, type and stored definition of ``topic``."""
    count, rows, msgtype, msgdef = 0, [], "", ""
    for name in files:
        db = sqlite3.connect(f"file:{folder / name}?immutable=1", uri=True)
        try:
            found = db.execute("SELECT id, type FROM topics WHERE name = ?", (topic,)).fetchone()
            if found is None:
                continue
            msgtype = found[1]
            count += db.execute("SELECT count(*) FROM messages WHERE topic_id = ?",
                                (found[0],)).fetchone()[0]
            rows += db.execute("SELECT timestamp, data FROM messages WHERE topic_id = ? "
                               "ORDER BY timestamp, id", (found[0],)).fetchall()
        finally:
            db.close()
    return count, rows, msgtype, msgdef


def mcap_rows(folder: Path, files: list[str], topic: str) -> tuple[int, list, str, str]:
    """Statistics count, (log time, raw) rows in order, schema name and text of ``topic``."""
    count, rows, msgtype, msgdef = 0, [], "", ""
    for name in files:
        with open(folder / name, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            ids = [cid for cid, ch in summary.channels.items() if ch.topic == topic]
            count += sum(summary.statistics.channel_message_counts.get(cid, 0) for cid in ids)
            for schema, _, message in reader.iter_messages(topics=[topic]):
                rows.append((message.log_time, message.data))
                msgtype, msgdef = schema.name, schema.data.decode()
    return count, rows, msgtype, msgdef


def ros2_reference(folder: Path, topic: str) -> tuple[int, int, list[int], list[object]]:
    """Stated count, storage count, record times and messages of ``topic``, decoded with
    the standard type of the default distribution or, for a type it lacks, the
    definition the storage holds."""
    info, stated = stated_counts(folder)
    files = [Path(p).name for p in info["relative_file_paths"]]
    rows_of = sqlite_rows if info["storage_identifier"] == "sqlite3" else mcap_rows
    held, rows, msgtype, msgdef = rows_of(folder, files, topic)
    store = STANDARD
    if msgtype not in STANDARD.fielddefs:
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(msgdef, msgtype))
    return (stated.get(topic, 0), held, [t for t, _ in rows],
            [store.deserialize_cdr(raw, msgtype) for _, raw in rows])


def expected_column(role: str, field: str, spec, messages: list[object]) -> list:
    """The dataset column a role takes from the messages, converted by hand."""
    values = [getattr(m, field) for m in messages]
    if role == "heading":
        assert (spec.heading_units, spec.heading_ref) == ("rad", "math")
        return [(90.0 - math.degrees(v)) % 360.0 for v in values]
    if role == "value":
        return [float(v) * spec.scale + spec.offset for v in values]
    return [float(v) for v in values] if role in ("x", "y") else values


@pytest.mark.parametrize("entry", BAGS, ids=[e.rel for e in BAGS])
def test_every_mapped_topic_is_read_as_the_bag_holds_it(entry, tmp_path):
    copy = tmp_path / entry.path.name
    (shutil.copytree if entry.path.is_dir() else shutil.copy)(entry.path, copy)
    before = tree_hashes(tmp_path)
    profile = profile_of(entry)
    specs = [s for s in profile.specs() if s.from_profile]
    if not specs:
        with AnyReader([copy]) as reader:
            assert reader.message_count == 0, "a bag with messages needs a profile here"
        with pytest.raises(IngestError, match="holds no message"):
            RosbagReader().read(copy, profile, None)
        assert tree_hashes(tmp_path) == before
        return
    data = RosbagReader().read(copy, profile, None)
    assert tree_hashes(tmp_path) == before, "reading changed the input"
    for spec in specs:
        if entry.path.is_dir():
            stated, held, times, messages = ros2_reference(copy, spec.topic)
            assert held == stated, f"{spec.topic}: the storage and metadata.yaml disagree"
        else:
            held, times, messages = ros1_reference(copy, spec.topic)
        assert held > 0
        table = data.streams[spec.stream]
        assert len(table) == held
        assert table["time_ns"].tolist() == times  # the bag's record time, in its order
        for role, field in spec.fields.items():
            got = table[COLUMNS[role]].tolist()
            want = expected_column(role, field, spec, messages)
            if role == "mode":
                assert got == want
            else:
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert data.provenance[0].complete
