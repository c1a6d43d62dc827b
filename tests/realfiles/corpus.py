"""The corpus of real files under ``tests/data``: every input found, with how to ingest it.

An *input* is a file whose suffix names a log format cptlogs reads (``INPUT_SUFFIXES``),
or a ROS 2 bag folder (a folder holding ``metadata.yaml``, taken whole). A file dropped
into ``tests/data`` is in the corpus without new code: it is ingested with no option and
must keep the contract of :mod:`fuzzkit.contract`. ``tests/data/corpus.toml`` adds, for
the inputs matched by a glob, the ``--profile`` files or names to ingest them with, extra
options, what the outcome must be (``must_succeed``: a reason the file holds intact
data; ``must_refuse``: a reason nothing in it is a mission), the ``instrument`` or writer
that made it and, with ``aggregate = true``, that the corpus table of ``docs/ingest.md``
(:mod:`table`) lists these inputs one row per name stem and outcome, not one per file.
"""

import tomllib
from dataclasses import dataclass, field
from fnmatch import fnmatch
from pathlib import Path

DATA = Path(__file__).resolve().parent.parent / "data"
MANIFEST = DATA / "corpus.toml"
INPUT_SUFFIXES = (".mcap", ".bag", ".ad2cp", ".pd0", ".000", ".enx", ".alog", ".gz")
ROS2_METADATA = "metadata.yaml"


@dataclass(frozen=True)
class Entry:
    """One real input: its path, the ``ingest`` options it takes and its expected outcome."""

    path: Path
    options: tuple[str, ...] = ()
    must_succeed: str | None = None
    must_refuse: str | None = None
    tags: frozenset[str] = field(default_factory=frozenset)
    instrument: str | None = None
    aggregate: bool = False

    @property
    def rel(self) -> str:
        """The path under ``tests/data``, the entry's name in test ids."""
        return self.path.relative_to(DATA).as_posix()

    @property
    def profiles(self) -> tuple[str, ...]:
        """The ``--profile`` files or names of the options, in order (later ones win).

        Raises ``ValueError`` when the options hold anything else, which only the command
        line takes."""
        flags, values = self.options[::2], self.options[1::2]
        if any(flag != "--profile" for flag in flags) or len(flags) != len(values):
            raise ValueError(f"{self.rel}: options {self.options} are not --profile alone")
        return tuple(values)

    @property
    def kind(self) -> str:
        """``adcp``, ``mcap`` or ``rosbag``: which reference decoder checks it."""
        if self.path.is_dir() or self.path.suffix == ".bag":
            return "rosbag"
        if self.path.suffix == ".mcap":
            return "mcap"
        return "adcp"


def inputs(root: Path = DATA) -> list[Path]:
    """Every input under ``root``, sorted: files by suffix, ROS 2 bag folders whole."""
    bags = sorted(p.parent for p in root.rglob(ROS2_METADATA))
    files = [p for p in sorted(root.rglob("*"))
             if p.is_file() and p.suffix.lower() in INPUT_SUFFIXES
             and not any(bag in p.parents for bag in bags)]
    return sorted([*bags, *files])


def entries(root: Path = DATA, manifest: Path = MANIFEST) -> list[Entry]:
    """The corpus: every input with the options and expectations the manifest gives it."""
    rules = tomllib.loads(manifest.read_text())["input"] if manifest.exists() else []
    return [_entry(path, root, rules) for path in inputs(root)]


def _entry(path: Path, root: Path, rules: list[dict]) -> Entry:
    rel = path.relative_to(root).as_posix()
    options: list[str] = []
    fields: dict[str, object] = {}
    tags: set[str] = set()
    for rule in rules:
        if not fnmatch(rel, rule["glob"]):
            continue
        for profile in rule.get("profiles", []):
            local = root / profile
            options += ["--profile", str(local if local.exists() else profile)]
        options += rule.get("options", [])
        tags |= set(rule.get("tags", []))
        fields.update({k: rule[k] for k in ("must_succeed", "must_refuse", "instrument",
                                            "aggregate") if k in rule})
    return Entry(path, tuple(options), tags=frozenset(tags), **fields)


def of_kind(kind: str) -> list[Entry]:
    """The corpus entries a reference decoder of ``kind`` checks."""
    return [e for e in entries() if e.kind == kind]
