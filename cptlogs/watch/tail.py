"""Following one input while it is written: read-only, never locked, into a private copy.

:class:`TailedFile` reads what a file gained since the last poll (opened ``O_RDONLY``,
no lock taken, the writer never disturbed), keeps the complete records
(:mod:`cptlogs.watch.framing`) in its copy and holds back a record still being
written.  It follows the name, as ``tail -F`` does: a file replaced by another (a new
inode: rotation, an editor's save), cut shorter than what was read (truncation),
whose first bytes changed (rewritten in place) or, a text file, whose last bytes read
changed (cut and written again past them between two polls) is read again from its
start, and :meth:`TailedFile.poll` says which.  :class:`TailedFolder` does the same for every file
of a folder (a CSV folder), and :class:`TailedPath` waits for an input that does not exist
yet.  The copies are what :mod:`cptlogs.watch.live` ingests.
"""

import os
from dataclasses import dataclass, field
from pathlib import Path

from cptlogs.watch.framing import SNIFF_BYTES, Framer, LineFramer, framer_for

READ_BYTES = 1 << 20
"""Bytes read from a file at a time."""
HEAD_BYTES = 64
"""The first bytes of a file kept to notice it rewritten in place, and the last bytes
read of a text file (cut and written again past them between two polls)."""


@dataclass
class Poll:
    """What one poll of an input found: the bytes of complete records added to its copy,
    the bytes it read in all, and the restarts (one line each: what happened to which
    file)."""

    added: int = 0
    read: int = 0
    restarts: list[str] = field(default_factory=list)

    def __iadd__(self, other: "Poll") -> "Poll":
        self.added += other.added
        self.read += other.read
        self.restarts += other.restarts
        return self


class TailedFile:
    """One file followed into ``copy`` (its complete records)."""

    def __init__(self, path: Path, copy: Path) -> None:
        self.path, self.copy = Path(path), Path(copy)
        self.fd: int | None = None
        self._reset()

    def _reset(self) -> None:
        self.offset = 0
        self.pending = b""
        self.head = b""
        self.end = b""
        self.framer: Framer | None = None
        self.copy.parent.mkdir(parents=True, exist_ok=True)
        self.copy.unlink(missing_ok=True)  # a copy exists once it holds a whole record

    @property
    def exists(self) -> bool:
        """Whether the file has been opened (it existed at some poll)."""
        return self.fd is not None

    def close(self) -> None:
        """Close the file (the copy stays)."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def poll(self) -> Poll:
        """Read what the file gained; restart on a replaced, truncated or rewritten file."""
        result = Poll()
        reason = self._changed()
        if reason:
            result.restarts.append(f"{self.path}: {reason}; reading it again from the start")
            self.close()
            self._reset()
        if self.fd is None:
            try:
                self.fd = os.open(self.path, os.O_RDONLY)
            except FileNotFoundError:
                return result
        while True:
            block = os.pread(self.fd, READ_BYTES, self.offset)
            if not block:
                break
            self.offset += len(block)
            result.read += len(block)
            self.pending += block
            self.end = (self.end + block)[-HEAD_BYTES:]
        if len(self.head) < HEAD_BYTES:
            self.head = os.pread(self.fd, HEAD_BYTES, 0)
        result.added = self._frame()
        return result

    def _changed(self) -> str | None:
        """Why the open file is no longer the one at the path, or None."""
        if self.fd is None:
            return None
        try:
            named = os.stat(self.path)
        except FileNotFoundError:
            return None  # removed: what was read stays until a new file appears
        opened = os.fstat(self.fd)
        if (named.st_dev, named.st_ino) != (opened.st_dev, opened.st_ino):
            return "replaced by a new file"
        if opened.st_size < self.offset:
            return f"truncated to {opened.st_size} bytes (after {self.offset} read)"
        if self.head and os.pread(self.fd, len(self.head), 0) != self.head:
            return "rewritten (its first bytes changed)"
        if isinstance(self.framer, LineFramer) and os.pread(
                self.fd, len(self.end), self.offset - len(self.end)) != self.end:
            return "rewritten (the last bytes read changed)"
        return None

    def _frame(self) -> int:
        if self.framer is None:
            head = self.head[:SNIFF_BYTES]
            self.framer = framer_for(head, self.path.name)
            if self.framer is None:
                return 0
        n = self.framer.complete(self.pending)
        if n:
            with open(self.copy, "ab") as out:
                out.write(self.pending[:n])
            self.pending = self.pending[n:]
        return n


class TailedFolder:
    """Every regular, not hidden file of a folder followed into the folder ``copy``."""

    def __init__(self, path: Path, copy: Path) -> None:
        self.path, self.copy = Path(path), Path(copy)
        self.copy.mkdir(parents=True, exist_ok=True)
        self.files: dict[str, TailedFile] = {}

    @property
    def exists(self) -> bool:
        """Whether any file of the folder has been opened."""
        return any(f.exists for f in self.files.values())

    def close(self) -> None:
        """Close every file."""
        for tailed in self.files.values():
            tailed.close()

    def poll(self) -> Poll:
        """Poll every file; a file that appeared is followed from its start."""
        result = Poll()
        names = sorted(p.name for p in _entries(self.path))
        for name in names:
            if name not in self.files:
                self.files[name] = TailedFile(self.path / name, self.copy / name)
            result += self.files[name].poll()
        return result


def _entries(folder: Path) -> list[Path]:
    try:
        return [p for p in folder.iterdir() if p.is_file() and not p.name.startswith(".")]
    except FileNotFoundError:
        return []


class TailedPath:
    """An input that may not exist yet: followed as a folder or a file once it appears."""

    def __init__(self, path: Path, copy: Path) -> None:
        self.path, self.copy = Path(path), Path(copy)
        self.inner: TailedFile | TailedFolder | None = None

    @property
    def exists(self) -> bool:
        """Whether the input has been opened."""
        return self.inner is not None and self.inner.exists

    def close(self) -> None:
        """Close what was opened."""
        if self.inner is not None:
            self.inner.close()

    def poll(self) -> Poll:
        """Poll the file or folder, once there is one."""
        if self.inner is None:
            if self.path.is_dir():
                self.inner = TailedFolder(self.path, self.copy)
            elif self.path.exists():
                self.inner = TailedFile(self.path, self.copy)
            else:
                return Poll()
        return self.inner.poll()
