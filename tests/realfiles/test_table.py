"""The corpus table of ``docs/ingest.md`` lists every real file (:mod:`table`).

Regenerating the table decodes every file twice, with its reference decoder and with
cptlogs (over a minute on the 2-core machine), so the suite does not: these checks read
the section as it is, without decoding. They fail when an input of the corpus is missing
from it (a file added to ``tests/data`` without ``python tests/realfiles/table.py``), when
a row names no input, when an aggregated row counts other files than its glob matches, or
when a row's instrument or outcome (refused or not) is not the manifest's.
``python tests/realfiles/table.py --check`` compares the section with a fresh generation.
"""

import re
from fnmatch import fnmatchcase
from pathlib import Path

import pytest
from corpus import DATA, Entry, entries
from table import (
    BEGIN,
    DOC,
    END,
    HEADER,
    REFUSED,
    ROW,
    Row,
    aggregated,
    listed,
    section,
    with_section,
)

CORPUS = entries()
CELL = re.compile(r"(?<!\\)\|")
"""The cell separator of a row (``\\|`` is a pipe inside a cell)."""


@pytest.fixture(scope="module")
def rows() -> list[tuple[str, int]]:
    return listed(DOC.read_text())


def test_the_section_has_its_markers_and_header():
    doc = DOC.read_text()
    assert doc.count(BEGIN) == 1 and doc.count(END) == 1
    assert section(doc).startswith(HEADER + "\n")


def test_every_input_of_the_corpus_is_in_one_row_or_group(rows):
    labels = [label for label, _ in rows]
    missing = [e.rel for e in CORPUS if not any(fnmatchcase(e.rel, lab) for lab in labels)]
    assert not missing, "run python tests/realfiles/table.py"
    for entry in CORPUS:
        if not entry.aggregate:
            assert labels.count(entry.rel) == 1, entry.rel


def test_each_row_counts_the_inputs_its_label_matches(rows):
    for label in dict.fromkeys(label for label, _ in rows):
        matched = sum(fnmatchcase(e.rel, label) for e in CORPUS)
        assert matched == sum(n for lab, n in rows if lab == label), label
    assert sum(n for _, n in rows) == len(CORPUS)


def test_the_717_mcap_conformance_variants_are_aggregated(rows):
    conformance = [(label, n) for label, n in rows if label.startswith("mcap-conformance/")]
    assert sum(n for _, n in conformance) == 717
    assert len(conformance) < 10


def test_each_row_agrees_with_the_manifest_on_instrument_and_outcome():
    """The instrument cell is the manifest's, and a row refuses exactly when the manifest
    says its inputs must be refused (a stale table after a manifest change fails here)."""
    doc = DOC.read_text()
    for line in section(doc).splitlines():
        row = ROW.match(line)
        if row is None:
            continue
        _, instrument, _, kept, _ = (c.strip() for c in CELL.split(line)[1:-1])
        for entry in (e for e in CORPUS if fnmatchcase(e.rel, row["label"])):
            assert instrument == entry.instrument, entry.rel
            assert (kept == REFUSED) == bool(entry.must_refuse), entry.rel


def test_every_input_names_its_instrument_or_writer():
    assert [e.rel for e in CORPUS if not e.instrument] == []


def _entry(rel: str) -> Entry:
    return Entry(DATA / rel, aggregate=True)


def test_aggregated_rows_group_by_stem_and_outcome():
    def row(outcome: str) -> Row:
        return Row("", 1, "writer", "1 message", "nothing", outcome)

    measured = [(_entry("f/One-a.mcap"), row("refused: x")),
                (_entry("f/One-b.mcap"), row("refused: y")),
                (_entry("f/One.mcap"), row("refused: x")),
                (_entry("f/Two-a.mcap"), row("refused: x")),
                (Entry(DATA / "g/h.bag"), row("none"))]
    got = [(r.label, r.files, r.dropped) for r in aggregated(measured)]
    assert got == [("f/One*", 2, "refused: x"), ("f/One*", 1, "refused: y"),
                   ("f/Two*", 1, "refused: x"), ("", 1, "none")]


def test_a_row_of_several_files_reads_back_with_its_count():
    line = Row("f/One*", 1234, "w", "r", "k", "a | b").markdown()
    assert line == "| `f/One*` (1,234 files) | w | r | k | a \\| b |"
    doc = with_section(f"intro\n{BEGIN}\nold\n{END}\nrest\n", f"{HEADER}\n{line}")
    assert doc == f"intro\n{BEGIN}\n\n{HEADER}\n{line}\n\n{END}\nrest\n"
    assert listed(doc) == [("f/One*", 1234)]


def test_only_profile_options_name_profiles():
    assert Entry(Path("x"), ("--profile", "a", "--profile", "b")).profiles == ("a", "b")
    with pytest.raises(ValueError, match="not --profile alone"):
        _ = Entry(DATA / "x.bag", ("--ros-distro", "humble")).profiles
