"""The lock by which a writer's files say that it lives.

A writer holds an exclusive ``flock`` on what it is still working on: the
journal of a directory replace (:mod:`cptlogs.files.journal`) and the temporary
directory it writes a directory output into (:mod:`cptlogs.files.atomic`).  The
kernel releases the lock when the writer's last descriptor closes, which a killed
process does before it becomes a zombie, so "the lock can be taken" means "the writer is gone",
whatever process holds its PID later (a zombie keeps it; after a reboot or in a
container an unrelated process may get it).

``flock`` rather than a POSIX ``lockf``/``fcntl`` record lock: a record lock
belongs to the process, so a second open in the writer's own process (another
thread) would take it too, and closing any descriptor of the file would drop
it.  An open-file-description lock (``F_OFD_SETLK``) avoids both but is
Linux-specific, and its exclusive form needs the file open for writing; an
exclusive ``flock`` works on a descriptor opened to read, on Linux, macOS and
the BSDs.
"""

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path


def lock_new(fd: int, path: Path) -> bool:
    """Lock ``fd``, just created as ``path``, and say whether ``path`` still names it.

    Between the creation and the lock, a reader may find the file unlocked, take it
    for a dead writer's and remove it; then ``False``: make another one.
    """
    fcntl.flock(fd, fcntl.LOCK_EX)  # waits only while such a reader holds it
    return _same_file(fd, path)


@contextlib.contextmanager
def taken(path: Path) -> Iterator[int | None]:
    """A descriptor of ``path`` holding its lock while the block runs: its writer is gone.

    ``None``: there is no such file (or no longer: it was removed or replaced before
    the lock was taken).  Raises :class:`BlockingIOError` while its writer holds it.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except (FileNotFoundError, NotADirectoryError):
        yield None
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        yield fd if _same_file(fd, path) else None
    finally:
        os.close(fd)


def writer_lives(path: Path) -> bool:
    """Whether the writer of ``path`` holds its lock (or it cannot be opened to tell)."""
    try:
        with taken(path):
            return False
    except (BlockingIOError, PermissionError):
        return True


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``path`` still names the file open as ``fd``."""
    try:
        there = os.stat(path)
    except FileNotFoundError:
        return False
    here = os.fstat(fd)
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)
