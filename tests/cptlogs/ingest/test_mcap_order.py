"""The MCAP reader's record order: the rows' own times in file order (the stream's clock),
no reach, the mapped channels as sources, local only without summary or damage; checked
on small files written with the ``mcap`` library, times chosen by hand."""

import json
from pathlib import Path

import mcap.writer

from cptlogs.ingest.mcap import McapReader
from cptlogs.ingest.profile import Profile, parse_profile

S = 1_000_000_000


def _log(path: Path, chem: list[tuple[int, float]], finish: bool = False) -> Path:
    """A chem topic of JSON messages ``(log_time_s, t)`` (``t``: a time field, s); cut
    short (no summary, no footer) unless ``finish``."""
    with open(path, "wb") as out:
        writer = mcap.writer.Writer(out, use_chunking=False)
        writer.start()
        schema = writer.register_schema("chem.json", "jsonschema", b"{}")
        channel = writer.register_channel("/fluorometer", "json", schema)
        for log_s, t in chem:
            writer.add_message(channel, log_s * S, json.dumps({"value": 1.0, "t": t}).encode(),
                               log_s * S)
        if finish:
            writer.finish()
    return path


def _order(path: Path, profile: Profile | None = None):
    return McapReader().read(path, profile or Profile(), None).order


def test_log_times_in_file_order(tmp_path):
    order = _order(_log(tmp_path / "a.mcap", [(3, 0), (5, 0), (9, 0)]))
    assert (order.first_ns, order.last_ns, order.ordered) == (3 * S, 9 * S, True)
    assert order.reach_ns == 0 and order.local
    assert order.sources == (("/fluorometer", "chem.json"),)
    late = _order(_log(tmp_path / "b.mcap", [(3, 0), (9, 0), (5, 0)]))
    assert (late.first_ns, late.last_ns, late.ordered) == (3 * S, 9 * S, False)


def test_a_time_field_is_the_rows_time(tmp_path):
    """In log-time order, but the rows' times (the field ``t``) go back: not ordered."""
    profile = parse_profile({"chem": {"topic": "/fluorometer", "value": "value", "time": "t"}}, "p")
    order = _order(_log(tmp_path / "a.mcap", [(1, 20.0), (2, 10.0), (3, 30.0)]), profile)
    assert (order.first_ns, order.last_ns, order.ordered) == (20 * S, 30 * S, False)


def test_a_finished_file_is_not_local(tmp_path):
    """Its summary is the whole file's."""
    assert not _order(_log(tmp_path / "a.mcap", [(1, 0), (2, 0)], finish=True)).local
