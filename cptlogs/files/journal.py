"""The journal of a directory replace, locked while its writer lives.

A directory replace (:func:`cptlogs.files.atomic.atomic_dir`) creates the journal
``.NAME.cptlogs-replace.json`` beside the target before its first rename, locks
it before writing a byte (:mod:`cptlogs.files.writerlock`) and holds the lock until
the replace is done.  A reader that takes the lock knows the writer is gone
and may finish or roll back the replace; one that cannot take it knows the
replace is in progress.  A journal of an older cptlogs holds no lock; it counts
as left by a writer that is gone, whatever its PID.
"""

import contextlib
import json
import os
import stat
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path

from cptlogs.errors import ReplaceInProgressError
from cptlogs.files.textfiles import loads
from cptlogs.files.writerlock import lock_new, taken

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
        if lock_new(fd, journal):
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
    with contextlib.ExitStack() as stack:
        try:
            fd = stack.enter_context(taken(journal))
        except BlockingIOError:
            raise _in_progress(shown or target, journal) from None
        yield None if fd is None else _text(fd)


def _text(fd: int) -> str | None:
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        return None  # not a journal cptlogs writes; validate lists it
    return os.pread(fd, MAX_BYTES, 0).decode("utf-8", errors="replace")


def refuse_if_replacing(target: Path) -> None:
    """Raise :class:`ReplaceInProgressError` if a replace of ``target`` is in progress."""
    with claim(target):
        pass


def _in_progress(target: Path, journal: Path) -> ReplaceInProgressError:
    return ReplaceInProgressError(f"{target}: another cptlogs process is replacing it"
                                  f"{_started(journal)}; try again when it ends")


def _started(journal: Path) -> str:
    """`` (pid N, started TIME)`` from ``journal``; empty if it does not say both."""
    try:
        fd = os.open(journal, os.O_RDONLY | os.O_NONBLOCK)
        try:
            doc = loads(os.read(fd, MAX_BYTES))
        finally:
            os.close(fd)
        pid, started = doc["pid"], datetime.fromisoformat(doc["started"])
    except (OSError, ValueError, KeyError, TypeError):
        return ""
    if not isinstance(pid, int) or isinstance(pid, bool):
        return ""
    return f" (pid {pid}, started {started.isoformat(timespec='seconds')})"
