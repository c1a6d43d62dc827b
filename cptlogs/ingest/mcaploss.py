"""What a damaged MCAP file lost: the notes that mark its provenance incomplete.

The damage the record scanner found; a data section whose CRC does not match
although every record read; a file that ends without its footer record and
closing magic (cut short, or still being written, even on a record boundary);
the messages the summary's Statistics record counts but the scan did not read
(per topic when it counts per channel); messages dropped for times not
representable as int64 nanoseconds, for not being JSON objects in a damaged
file, or for a channel record that was lost; and a ``cpt`` metadata record the
summary indexes but the scan could not read, or that the damaged or missing
part of a file without summary could have held.  Any note at all means
``complete: false``.
"""

from pathlib import Path

from mcap.records import Channel, Statistics

from cptlogs.ingest.mcapscan import Damage, RecordScanner, Summary

DROPPED = {
    "bad_times": "have a time at or after 2**63 ns (not representable as int64 "
                 "nanoseconds; damaged)",
    "not_json": "are not JSON objects in a damaged file (damaged themselves)",
}
"""Why messages that were read are dropped, as the notes say it."""
SHOWN_RANGES = 4
"""Damaged byte ranges named in a note; the rest are counted."""


def unfinished(path: Path | str, size: int, kept: int) -> str:
    """The note on a file of ``size`` bytes that ends without its footer record, ``kept``
    messages read."""
    return (f"{path}: ends at byte {size} without the footer record and closing magic of a "
            "finished MCAP file: cut short, or still being written; "
            f"{kept} messages read, whatever followed is missing")


def losses(path: Path, scanner: RecordScanner, summary: Summary | None,
           counts: dict[str, int], dropped: dict[str, dict[str, int]]) -> list[str]:
    """One-line notes on everything of ``path`` that was damaged or dropped (empty: none).

    ``counts`` are the messages kept per topic; ``dropped`` the messages read but
    dropped, per reason (``DROPPED``) and topic.
    """
    kept = sum(counts.values())
    notes = []
    if scanner.recovered:
        notes.append(f"{path}: records at bytes {_list(sorted(scanner.recovered))} have a "
                     "damaged opcode; their bodies are chunks whose CRC matches and were read")
    stats = summary.statistics if summary else None
    channels = summary.channels if summary else {}
    if scanner.damage:
        where = f"{path}: damaged or cut short at {_ranges(scanner.damage)}"
        if stats is None:
            notes.append(f"{where}; {kept} messages kept (no readable summary to count "
                         "what was lost)")
        else:
            notes.append(f"{where}; {_lost(stats, kept, channels, counts)}")
    elif stats is not None and stats.message_count != kept + sum(
            n for per_topic in dropped.values() for n in per_topic.values()):
        notes.append(f"{path}: the summary's statistics disagree with the records read: "
                     f"{_lost(stats, kept, channels, counts)}")
    if scanner.data_crc_mismatch:
        notes.append(f"{path}: the data section's CRC (in its DataEnd record) does not match "
                     "its bytes: a record that no other check covers is damaged, so messages "
                     f"may be altered or lost; {kept} messages read")
    if not scanner.ends_with_footer:
        notes.append(unfinished(path, scanner.size, kept))
    notes.extend(f"{path}: {n} messages on {topic} {DROPPED[reason]} and were dropped"
                 for reason, per_topic in dropped.items() for topic, n in sorted(per_topic.items()))
    if scanner.orphans:
        notes.append(f"{path}: {scanner.orphans} messages on channels whose channel record was "
                     "damaged were dropped")
    return notes


def metadata_loss(path: Path, incomplete: bool, summary: Summary | None, cpt_read: bool,
                  name: str) -> tuple[list[str], str | None]:
    """Notes when the ``name`` metadata record may be lost, and why the origin surely is.

    When the summary indexes the record but it could not be read, the log's
    origin and source are unknown; the second value says so, and ingest refuses
    unless the origin is given explicitly (the frame would silently move to the
    first fix).
    """
    if cpt_read:
        return [], None
    index = summary.metadata_index.get(name) if summary else None
    if index:
        lost = (f"{path}: the {name} metadata record (byte {index[0][0]}) is damaged: "
                "origin/source unknown")
        return [f"{lost}; the log's source and chem settings are lost"], lost
    if incomplete and summary is None:
        return [f"{path}: the damaged or missing part could have held a {name} metadata "
                "record: if the log had one, its origin and source are lost and the origin "
                "is the first fix; give the origin explicitly if you know it"], None
    return [], None


def _lost(stats: Statistics, kept: int, channels: dict[int, Channel],
          counts: dict[str, int]) -> str:
    expected = stats.message_count
    text = f"{expected - kept} of {expected} messages lost, {kept} kept"
    per_topic: dict[str, int] = {}
    for cid, n in stats.channel_message_counts.items():
        channel = channels.get(cid)
        if channel is not None:
            per_topic[channel.topic] = per_topic.get(channel.topic, 0) + n
    short = {t: n - counts.get(t, 0) for t, n in sorted(per_topic.items())
             if n != counts.get(t, 0)}
    if short:
        text += " (" + ", ".join(f"{t}: {n}" for t, n in short.items()) + ")"
    return text


def _ranges(damage: list[Damage]) -> str:
    merged: list[list] = []
    for d in damage:
        if merged and d.start <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], d.end)
        else:
            merged.append([d.start, d.end, d.reason])
    shown = ", ".join(f"bytes {a}-{b} ({why})" for a, b, why in merged[:SHOWN_RANGES])
    more = len(merged) - SHOWN_RANGES
    return shown + (f" and {more} more ranges" if more > 0 else "")


def _list(values: list[int]) -> str:
    return ", ".join(map(str, values))
