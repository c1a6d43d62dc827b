"""A ROS 2 bag folder: ``metadata.yaml`` for what the bag states, each storage file for
what it holds.

rosbags' folder reader pairs each topic of ``metadata.yaml`` with the storage's topics
by name, type and offered QoS profiles, and yields nothing for a topic whose profiles
disagree: rosbag2's own talker test bag states ``deadline: {sec: 0, nsec: 0}`` in its
``metadata.yaml`` and ``2147483647 s`` in its database, so rosbags reads none of its 20
messages.  cptlogs therefore reads each storage file (``.db3``, ``.mcap``) with rosbags'
reader of that storage and the topics the file itself holds, and takes from
``metadata.yaml`` the files and the message count it states per topic, compared with
what the storage holds and what was read (:func:`read_rosbag2`).

An sqlite3 file is opened immutable by rosbags (nothing is locked or written, not even
the ``-shm`` index), which also skips its write-ahead log.  A ``-wal`` file holding
frames (a recorder killed before it checkpointed) is therefore applied to a copy of the
database in a temporary folder, and the copy is read: the input is never opened for
writing, which would checkpoint and change it.  A bag compressed with zstd (per file or
per message) is read through rosbags' folder reader, which decompresses it.  An MCAP
storage file that rosbags cannot open because the QoS metadata of topics not mapped is
damaged is read with cptlogs' own MCAP scanner instead (:mod:`cptlogs.ingest.rosbag2mcap`).
"""

import shutil
import sqlite3
import tempfile
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path, PurePath

from cptlogs.errors import CptlogsError, IngestError
from cptlogs.imports import optional_module
from cptlogs.ingest.rosbag2mcap import ScannedStorage, damaged_qos, scanned_storage
from cptlogs.ingest.rosdecode import BagContent, Decoders, check_read, read_topics, shown

METADATA = "metadata.yaml"
ROSBAG2_KEY = "rosbag2_bagfile_information"
"""The top-level key of a rosbag2 ``metadata.yaml``."""
STORAGE_SUFFIXES = {"sqlite3": ".db3", "mcap": ".mcap"}
WAL_SUFFIX = "-wal"


@dataclass(frozen=True)
class StatedBag:
    """What ``metadata.yaml`` states: the storage files, each topic's message type and
    count, and the compression mode (``None``, ``"file"`` or ``"message"``)."""

    files: tuple[Path, ...]
    types: dict[str, str]
    counts: dict[str, int]
    compression: str | None


def read_rosbag2(path: Path, wanted: set[str], decoders: Decoders) -> BagContent:
    """Every message on ``wanted`` topics of the ROS 2 bag folder ``path``, decoded.

    The counts of ``metadata.yaml`` are checked against the storage's for the mapped
    topics: a difference is a note, and fewer messages stored than stated leaves the
    bag incomplete.
    """
    stated = read_metadata(path)
    bag = BagContent()
    try:
        with ExitStack() as stack:
            for source in _sources(path, stated, stack, bag.notes):
                _read_storage(bag, source, wanted, decoders)
    except CptlogsError:
        raise
    except Exception as err:  # rosbags' (and its storage's) failure on this folder
        raise IngestError(f"{path}: cannot read this ROS 2 bag ({shown(err)})") from err
    check_read(bag, wanted, str(path), "its storage")
    _compare(bag, stated, wanted, path)
    return bag


def _read_storage(bag: BagContent, source: Path, wanted: set[str], decoders: Decoders) -> None:
    """The messages of one storage file (or a compressed folder) read into ``bag``, by
    rosbags, or by cptlogs' MCAP scanner when only QoS metadata of topics not mapped stops
    rosbags from opening an MCAP file (:mod:`cptlogs.ingest.rosbag2mcap`)."""
    rosbag2 = optional_module("rosbags.rosbag2", "rosbags", "ros", "reading ROS bags")
    try:
        reader = rosbag2.Reader(source)
        reader.open()
    except Exception:
        storage = (_scanned_instead(bag, source, wanted)
                   if source.suffix == STORAGE_SUFFIXES["mcap"] else None)
        if storage is None:
            raise
        read_topics(bag, storage, wanted, decoders)
        return
    try:
        read_topics(bag, reader, wanted, decoders)
    finally:
        reader.close()


def _scanned_instead(bag: BagContent, source: Path, wanted: set[str]
                     ) -> ScannedStorage | None:
    """The MCAP storage ``source`` that rosbags cannot open, read by cptlogs' scanner, with
    a note, when QoS metadata of topics not mapped is what stops rosbags and the file has
    no other damage; else None (rosbags' error stands)."""
    damaged = damaged_qos(source)
    mapped = sorted(wanted & set(damaged))
    if mapped:
        raise IngestError(f"{source}: the QoS metadata of topic {mapped[0]}, which the profile "
                          f"maps, is damaged ({damaged[mapped[0]]}); the bag cannot be read")
    storage = scanned_storage(source) if damaged else None
    if storage is None:
        return None
    bag.lose(f"{source}: the QoS metadata of {', '.join(sorted(damaged))} (not mapped) is "
             f"damaged ({next(iter(damaged.values()))}), which stops rosbags' reader: read "
             "with cptlogs' MCAP record scanner instead, no other damage found")
    return storage


def read_metadata(path: Path) -> StatedBag:
    """The files, topics and counts ``path/metadata.yaml`` states; IngestError naming
    what is wrong with it."""
    meta = path / METADATA
    yaml = optional_module("ruamel.yaml", "rosbags", "ros", "reading ROS bags")
    try:
        info = yaml.YAML(typ="safe").load(meta.read_text(encoding="utf-8"))[ROSBAG2_KEY]
        storage = info["storage_identifier"]
        names = [PurePath(name).name for name in info["relative_file_paths"]]
        topics = [(t["topic_metadata"]["name"], t["topic_metadata"]["type"],
                   int(t["message_count"])) for t in info["topics_with_message_count"] or ()]
        mode = str(info.get("compression_mode") or "").lower()
    except OSError as err:
        raise IngestError(f"cannot read {meta}: {err.strerror}") from err
    except Exception as err:  # not the YAML, or not the keys, of a rosbag2 bag
        raise IngestError(f"{meta}: not a valid rosbag2 metadata file ({shown(err)})") from err
    if storage not in STORAGE_SUFFIXES:
        raise IngestError(f"{meta}: storage {storage!r} is not one cptlogs reads "
                          f"({', '.join(STORAGE_SUFFIXES)})")
    files = tuple(path / name for name in names)
    missing = [f.name for f in files if not f.is_file()]
    if missing:
        raise IngestError(f"{meta} names storage files that are not in the folder: "
                          f"{', '.join(missing)}")
    counts: dict[str, int] = {}
    for topic, _, count in topics:
        counts[topic] = counts.get(topic, 0) + count
    return StatedBag(files=files, types={topic: kind for topic, kind, _ in topics},
                     counts=counts, compression=mode if mode not in ("", "none") else None)


def _sources(path: Path, stated: StatedBag, stack: ExitStack, notes: list[str]) -> list[Path]:
    """What to open with rosbags: each storage file (a WAL applied to a copy), or the
    folder when it is compressed."""
    if stated.compression:
        return [path]
    return [_with_wal_applied(f, stack, notes) for f in stated.files]


def _with_wal_applied(storage: Path, stack: ExitStack, notes: list[str]) -> Path:
    """``storage``, or a copy of it with its write-ahead log applied when that holds frames."""
    wal = storage.with_name(storage.name + WAL_SUFFIX)
    size = wal.stat().st_size if wal.is_file() else 0
    if storage.suffix != STORAGE_SUFFIXES["sqlite3"] or not size:
        return storage
    folder = stack.enter_context(tempfile.TemporaryDirectory(prefix="cptlogs-wal-"))
    copy = Path(folder) / storage.name
    shutil.copyfile(storage, copy)
    shutil.copyfile(wal, copy.with_name(wal.name))
    try:
        db = sqlite3.connect(copy)
        try:
            db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        finally:
            db.close()
    except sqlite3.Error as err:
        raise IngestError(f"{storage}: its write-ahead log {wal.name} cannot be applied "
                          f"({shown(err)})") from err
    notes.append(f"{storage}: its write-ahead log {wal.name} holds {size} bytes, which a "
                 "read-only reader skips (a recorder stopped before it checkpointed): read "
                 "from a copy with the log applied, the input unchanged")
    return copy


def _compare(bag: BagContent, stated: StatedBag, wanted: set[str], path: Path) -> None:
    """Notes where the storage holds other counts than ``metadata.yaml`` states."""
    for topic, kind in stated.types.items():
        bag.types.setdefault(topic, kind)
        bag.counts.setdefault(topic, 0)
    for topic in sorted(wanted & set(stated.counts)):
        held, said = bag.counts[topic], stated.counts[topic]
        if held == said:
            continue
        note = (f"{path}: topic {topic}: {METADATA} states {said} messages, its storage "
                f"holds {held}; {bag.read(topic)} read")
        if held < said:
            bag.lose(f"{note} ({said - held} missing)")
        else:
            bag.notes.append(note)
