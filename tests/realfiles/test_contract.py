"""The one contract every real file under ``tests/data`` keeps (see :mod:`corpus`).

Each input is ingested as a user would (``cptlogs ingest INPUT -o OUT`` with the options
``tests/data/corpus.toml`` gives it) from a copy in its own folder: it gives exit 0 and a
dataset that validates, or exit 2 and one line saying why; never a traceback, never a
partial output, never a changed input. The reference-decoder checks of each kind
(``test_*_reference.py``) run over the same corpus.
"""

import shutil
from pathlib import Path

import pytest
from corpus import Entry, entries
from fuzzkit.contract import Case, check
from fuzzkit.runner import Worker

CORPUS = entries()


@pytest.fixture(scope="module")
def worker():
    """The process that runs every command of this module (restarted after a crash)."""
    w = Worker()
    yield w
    w.stop()


def ingest_case(entry: Entry, work: Path) -> Case:
    """The contract case of ``entry``: its copy in ``work`` ingested to ``work/out``."""
    copy = work / entry.path.name
    (shutil.copytree if entry.path.is_dir() else shutil.copy)(entry.path, copy)
    out = work / "out"
    return Case("real files", entry.rel, ["ingest", str(copy), *entry.options, "-o", str(out)],
                work, output=out, must_succeed=entry.must_succeed,
                must_refuse=entry.must_refuse, tally=False)


def test_the_corpus_holds_every_kind():
    """The corpus finds the real ADCP files, MCAP files and bags (a guard on discovery)."""
    kinds = {e.kind for e in CORPUS}
    assert kinds == {"adcp", "mcap", "rosbag"}
    assert sum(e.kind == "adcp" for e in CORPUS) >= 15


@pytest.mark.parametrize("entry", CORPUS, ids=[e.rel for e in CORPUS])
def test_ingest_keeps_the_contract(entry, worker, tmp_path):
    """Exit 0 with a valid dataset, or exit 2 with one line; nothing else changes."""
    check(worker, ingest_case(entry, tmp_path))
