"""Seeded byte-level mutations of a file, described as pieces of the original.

A mutated file is a list of pieces: spans of the original bytes kept in place
and new bytes.  An original record is *intact* when it lies wholly inside one
kept span; that is how the fuzz tests count, independently of the readers,
what a damaged file still holds.  Every mutation comes from
``numpy.random.default_rng(seed)`` so a failing case is reproduced by its seed.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

KINDS = ("bitflip", "bitflips", "overwrite", "truncate", "duplicate", "delete", "zero")
"""The mutation kinds, drawn uniformly."""
MAX_SPAN = 4096
"""Longest span (bytes) that ``duplicate``, ``delete`` and ``zero`` touch."""


@dataclass(frozen=True)
class Piece:
    """Original bytes ``[start, end)`` kept (``new`` is None), or new bytes."""

    start: int = 0
    end: int = 0
    new: bytes | None = None


@dataclass(frozen=True)
class Mutation:
    """One mutated file: its seed, what was done, and its pieces."""

    seed: int
    description: str
    pieces: tuple[Piece, ...]

    def apply(self, data: bytes) -> bytes:
        """The mutated bytes of original ``data``."""
        return b"".join(p.new if p.new is not None else data[p.start:p.end] for p in self.pieces)

    def intact(self, start: int, end: int) -> bool:
        """Whether original bytes ``[start, end)`` survive whole and contiguous."""
        return any(p.new is None and p.start <= start and end <= p.end for p in self.pieces)

    def __str__(self) -> str:
        return f"seed {self.seed}: {self.description}"


def mutate(data: bytes, seed: int) -> Mutation:
    """A random mutation of ``data`` drawn from ``default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    kind = KINDS[int(rng.integers(len(KINDS)))]
    description, pieces = _MAKERS[kind](data, rng)
    return Mutation(seed, f"{kind} {description}", tuple(p for p in pieces if _nonempty(p)))


def _nonempty(piece: Piece) -> bool:
    return bool(piece.new) if piece.new is not None else piece.end > piece.start


def _changes(data: bytes, edits: dict[int, int]) -> list[Piece]:
    """Pieces replacing single bytes at the offsets of ``edits``."""
    pieces, at = [], 0
    for offset in sorted(edits):
        pieces += [Piece(at, offset), Piece(new=bytes([edits[offset]]))]
        at = offset + 1
    return [*pieces, Piece(at, len(data))]


def _flips(data: bytes, rng: np.random.Generator, count: int) -> tuple[str, list[Piece]]:
    edits: dict[int, int] = {}
    for _ in range(count):
        offset, bit = int(rng.integers(len(data))), int(rng.integers(8))
        edits[offset] = edits.get(offset, data[offset]) ^ (1 << bit)
    edits = {k: v for k, v in edits.items() if v != data[k]}
    return f"at {sorted(edits)}", _changes(data, edits)


def _bitflip(data: bytes, rng: np.random.Generator) -> tuple[str, list[Piece]]:
    return _flips(data, rng, 1)


def _bitflips(data: bytes, rng: np.random.Generator) -> tuple[str, list[Piece]]:
    return _flips(data, rng, int(rng.integers(2, 33)))


def _overwrite(data: bytes, rng: np.random.Generator) -> tuple[str, list[Piece]]:
    offsets = rng.integers(len(data), size=int(rng.integers(1, 17)))
    edits = {int(o): int(rng.integers(256)) for o in offsets}
    edits = {k: v for k, v in edits.items() if v != data[k]}
    return f"bytes {edits}", _changes(data, edits)


def _span(data: bytes, rng: np.random.Generator) -> tuple[int, int]:
    start = int(rng.integers(len(data)))
    return start, min(len(data), start + int(rng.integers(1, MAX_SPAN + 1)))


def _truncate(data: bytes, rng: np.random.Generator) -> tuple[str, list[Piece]]:
    cut = int(rng.integers(len(data)))
    return f"at {cut} of {len(data)}", [Piece(0, cut)]


def _duplicate(data: bytes, rng: np.random.Generator) -> tuple[str, list[Piece]]:
    start, end = _span(data, rng)
    return f"[{start}, {end}) repeated", [Piece(0, end), Piece(start, end), Piece(end, len(data))]


def _delete(data: bytes, rng: np.random.Generator) -> tuple[str, list[Piece]]:
    start, end = _span(data, rng)
    return f"[{start}, {end}) removed", [Piece(0, start), Piece(end, len(data))]


def _zero(data: bytes, rng: np.random.Generator) -> tuple[str, list[Piece]]:
    start, end = _span(data, rng)
    if not any(data[start:end]):
        return f"[{start}, {end}) already zero", [Piece(0, len(data))]
    return f"[{start}, {end}) zeroed", [Piece(0, start), Piece(new=bytes(end - start)),
                                         Piece(end, len(data))]


_MAKERS: dict[str, Callable[[bytes, np.random.Generator], tuple[str, list[Piece]]]] = {
    "bitflip": _bitflip, "bitflips": _bitflips, "overwrite": _overwrite,
    "truncate": _truncate, "duplicate": _duplicate, "delete": _delete, "zero": _zero,
}
