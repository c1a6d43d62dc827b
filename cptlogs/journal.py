"""The journal of a directory replace, and the lock that says whether its writer lives.

A directory replace (:func:`cptlogs.atomic.atomic_dir`) writes the journal
``.NAME.cptlogs-replace.json`` beside the target before its first rename and
holds an exclusive ``flock`` on it until the replace is done.  The kernel
releases the lock when the writer's last descriptor closes, which a killed
process does before it becomes a zombie, so "the lock can be taken" means
"the writer is gone", whatever process holds its PID later.

``flock`` rather than a POSIX ``lockf``/``fcntl`` record lock: a record lock
belongs to the process, so a second open in the writer's own process (another
thread) would take it too, and closing any descriptor of the journal would drop
it.  An open-file-description lock (``F_OFD_SETLK``) avoids both but is
Linux-specific, and its exclusive form needs the journal open for writing; an
exclusive ``flock`` works on a descriptor opened to read, on Linux, macOS and
the BSDs.

A journal of an older cptlogs holds no lock; it counts as left by a writer
that is gone, whatever its PID.
"""

import contextlib
import fcntl
import json
import os
import stat
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path

from cptlogs.errors import ReplaceInProgressError
from cptlogs.jsonfile import loads

SUFFIX = ".cptlogs-replace.json"
MAX_BYTES = 1 << 16
"""More than any journal holds; a bigger file of that name is read only this far."""


def journal_path(target: Path) -> Path:
    """The journal of a replace of ``target``."""
    return target.with_name(f".{target.name}{SUFFIX}")


@contextlib.contextmanager
def hold(target: Path, new: Path, old: Path) -> Iterator[None]:
    """Hold the locked journal of a replace of ``target`` by ``new`` (its old copy moving
    to ``old``) while the block runs; remove it when the block succeeds.

    Raises :class:`ReplaceInProgressError` when another replace of ``target`` holds it.
    If the block fails, the journal stays and its lock goes: the next :func:`claim`
    resolves the replace.
    """
    journal = journal_path(target)
    fd = _create_locked(target, journal)
    try:
        text = json.dumps({"pid": os.getpid(), "new": new.name, "old": old.name,
                           "started": datetime.now(UTC).isoformat(timespec="seconds")})
        os.write(fd, (text + "\n").encode())
        os.fsync(fd)
        yield
        journal.unlink()
    finally:
        os.close(fd)


def _create_locked(target: Path, journal: Path) -> int:
    """A descriptor of a new ``journal``, locked before anything is written to it."""
    while True:
        try:
            fd = os.open(journal, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            raise _in_progress(target, journal) from None
        # A reader may hold the lock for an instant in between: it finds the journal
        # empty and removes it, and this one is made again.
        fcntl.flock(fd, fcntl.LOCK_EX)
        if _same_file(fd, journal):
            return fd
        os.close(fd)


@contextlib.contextmanager
def claim(target: Path, shown: Path | None = None) -> Iterator[str | None]:
    """The text of the journal a replace of ``target`` left, with its lock held while the
    block runs (``None``: no journal).  Raises :class:`ReplaceInProgressError` (naming
    ``shown``, by default ``target``) when its writer still holds it: the replace is in
    progress.  An empty text is a journal whose writer was gone before it wrote it, so
    before its first rename."""
    journal = journal_path(target)
    try:
        fd = os.open(journal, os.O_RDONLY | os.O_NONBLOCK)
    except (FileNotFoundError, NotADirectoryError):
        yield None
        return
    try:
        yield _locked_text(shown or target, journal, fd)
    finally:
        os.close(fd)


def _locked_text(shown: Path, journal: Path, fd: int) -> str | None:
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        return None  # not a journal cptlogs writes; validate lists it
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise _in_progress(shown, journal) from None
    if not _same_file(fd, journal):
        return None  # its replace ended between the open and the lock
    return os.pread(fd, MAX_BYTES, 0).decode("utf-8", errors="replace")


def refuse_if_replacing(target: Path) -> None:
    """Raise :class:`ReplaceInProgressError` if a replace of ``target`` is in progress."""
    with claim(target):
        pass


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``path`` still names the file open as ``fd``."""
    try:
        there = os.stat(path)
    except FileNotFoundError:
        return False
    here = os.fstat(fd)
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)


def _in_progress(target: Path, journal: Path) -> ReplaceInProgressError:
    return ReplaceInProgressError(f"{target}: another cptlogs process is replacing it"
                                  f"{_started(journal)}; try again when it ends")


def _started(journal: Path) -> str:
    """`` (pid N, started TIME)`` as far as ``journal`` says it."""
    try:
        doc = loads(journal.read_bytes()[:MAX_BYTES])
    except (OSError, ValueError):
        return ""
    if not isinstance(doc, dict):
        return ""
    said = [f"pid {doc['pid']}" if isinstance(doc.get("pid"), int) else "",
            f"started {doc['started']}" if isinstance(doc.get("started"), str) else ""]
    said = [s for s in said if s]
    return f" ({', '.join(said)})" if said else ""
