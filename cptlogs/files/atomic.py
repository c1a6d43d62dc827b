"""Atomic outputs: write into a temporary sibling, rename into place when complete.

An interrupted writer leaves no half-written result.  Whether an existing
target may be replaced is :func:`cptlogs.files.outputs.check_output`'s decision.  A
file replaces its target in one rename; a directory needs two (target to
``.NAME.PID.XXXXXXXX.old``, then the new one into place), so it is journaled
(:mod:`cptlogs.files.journal`).  A writer holds a lock on its journal and on its
temporary directory (``.NAME.PID.XXXXXXXX.tmp``) while it works on them
(:mod:`cptlogs.files.writerlock`).  :func:`recover` — run by every writer and by
``Mission.open`` — finishes or rolls back a replace whose writer is gone,
refuses while one is in progress, and removes the temporary siblings of writers
that are gone.  Every such action is logged as a warning.
"""

import contextlib
import logging
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from cptlogs.errors import OutputError
from cptlogs.files.journal import claim, hold, journal_path
from cptlogs.files.outputs import (
    ANY_FILE,
    MAX_NAME_BYTES,
    DirOutput,
    FileOutput,
    check_output,
    os_error,
    write_manifest,
)
from cptlogs.files.textfiles import loads
from cptlogs.files.writerlock import lock_new, writer_lives

log = logging.getLogger(__name__)
TMP = ".tmp"
OLD = ".old"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_dir(target: Path | str, kind: DirOutput, force: bool = False) -> Iterator[Path]:
    """Yield an empty temporary directory that replaces ``target`` when the block succeeds.

    The directory's manifest lists what the block wrote; see :mod:`cptlogs.files.outputs`.
    """
    target = Path(target)
    with _os_errors(target):
        recover(target)
        check_output(target, kind, force)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp, lock = _new_temporary_dir(target)
    try:
        with _os_errors(target):
            yield tmp
            write_manifest(tmp)
            recover(target)
            check_output(target, kind, force)
            _replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        os.close(lock)


@contextlib.contextmanager
def atomic_file(target: Path | str, force: bool = False,
                kind: FileOutput = ANY_FILE) -> Iterator[Path]:
    """Yield a temporary file path that replaces ``target`` when the block succeeds.

    ``kind`` says how an existing target is recognised as cptlogs' own; the
    default, any regular file, is for files inside a directory cptlogs owns.
    """
    target = Path(target)
    with _os_errors(target):
        recover(target)
        check_output(target, kind, force)
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=_prefix(target), suffix=TMP, dir=target.parent)
        os.close(fd)
        tmp = Path(name)
        os.chmod(tmp, 0o666 & ~_umask())
    try:
        with _os_errors(target):
            yield tmp
            check_output(target, kind, force)
            os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def _os_errors(target: Path, doing: str = "write") -> Iterator[None]:
    try:
        yield
    except OSError as err:
        raise os_error(target, err, doing) from err


def _prefix(target: Path) -> str:
    return f".{target.name}.{os.getpid()}."


def _new_temporary_dir(target: Path) -> tuple[Path, int]:
    """A new empty temporary directory beside ``target`` and the descriptor holding its
    lock (:mod:`cptlogs.files.writerlock`) while this process writes it."""
    while True:
        tmp = Path(tempfile.mkdtemp(prefix=_prefix(target), suffix=TMP, dir=target.parent))
        try:
            fd = os.open(tmp, os.O_RDONLY)
        except FileNotFoundError:
            continue  # a recover took it for a dead writer's
        if lock_new(fd, tmp):
            break
        os.close(fd)
    os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; results are not
    return tmp, fd


def _replace(tmp: Path, target: Path) -> None:
    """Move ``tmp`` into place at ``target``, journaled even when there is no target yet:
    the journal also keeps a second writer from renaming into a replace in progress."""
    old = tmp.with_name(tmp.name.removesuffix(TMP) + OLD)
    with hold(target, tmp, old):
        if os.path.lexists(target):
            os.rename(target, old)
        os.rename(tmp, target)
        _remove(old)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def _siblings(target: Path, suffix: str) -> list[tuple[Path, int | None]]:
    """Our temporary siblings of ``target`` ending in ``suffix``, with the writer's pid
    (``None`` for names of cptlogs versions that put none in)."""
    pattern = _sibling_name(target, suffix)
    try:
        names = os.listdir(target.parent)
    except (FileNotFoundError, NotADirectoryError):
        return []
    found = [(name, pattern.fullmatch(name)) for name in sorted(names)]
    return [(target.parent / name, int(m[1]) if m[1] else None) for name, m in found if m]


def _sibling_name(target: Path, suffix: str) -> re.Pattern[str]:
    """The names of ``target``'s temporary siblings ending in ``suffix``."""
    return re.compile(rf"\.{re.escape(target.name)}\.(?:(\d+)\.)?[a-z0-9_]{{8}}"
                      rf"{re.escape(suffix)}")


def recover(target: Path | str) -> None:
    """Finish or roll back a replace of ``target`` whose writer is gone and remove the
    temporary siblings dead writers left (a warning for each); the siblings of a live
    writer stay.  Raises :class:`~cptlogs.errors.ReplaceInProgressError` while another
    process is replacing ``target``."""
    shown, target = Path(target), Path(os.path.abspath(target))
    if not target.name or len(os.fsencode(target.name)) > MAX_NAME_BYTES:
        return  # no output of that name, so nothing to recover
    with _os_errors(target, "check for an interrupted write of"):
        with claim(target, shown) as text:
            if text is not None:
                _resume(target, text)
        for tmp, pid in _siblings(target, TMP):
            if not _writer_lives(tmp, pid):
                _remove(tmp)
                log.warning("removed %s, left by an interrupted write of %s", tmp, target)
        olds = [path for path, _ in _siblings(target, OLD)]
        if (not os.path.lexists(target) and len(olds) == 1
                and not os.path.lexists(journal_path(target))):
            os.rename(olds[0], target)
            log.warning("restored %s from %s, left by an interrupted replace", target, olds[0])


def _writer_lives(tmp: Path, pid: int | None) -> bool:
    """Whether the writer of the temporary ``tmp`` may still be running.

    A directory's writer holds its lock.  A file's is known by its PID alone: the
    library writing a file may lock it itself (HDF5 takes an exclusive ``flock`` on
    the NetCDF-4 file it writes), so cptlogs does not.
    """
    if tmp.is_dir() and not tmp.is_symlink():
        return writer_lives(tmp)
    return _alive(pid)


def _alive(pid: int | None) -> bool:
    """Whether process ``pid`` may still be running (this one counts: another thread)."""
    if pid is None:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _resume(target: Path, text: str) -> None:
    """Finish or roll back the replace the journal ``text`` describes (its lock held)."""
    journal = journal_path(target)
    if not text:
        journal.unlink()  # its writer was gone before it wrote it: nothing was moved
        log.warning("removed the empty %s, left by a write of %s killed before it "
                    "replaced anything", journal, target)
        return
    new, old = _journal_names(target, journal, text)
    if os.path.lexists(target):
        if old.exists():
            _remove(old)
            log.warning("finished the interrupted replace of %s", target)
        elif new.exists():
            _remove(new)
            log.warning("rolled back the interrupted replace of %s: kept the old one", target)
    elif new.exists():
        os.rename(new, target)
        _remove(old)
        log.warning("finished the interrupted replace of %s", target)
    elif old.exists():
        os.rename(old, target)
        log.warning("rolled back the interrupted replace of %s: kept the old one", target)
    journal.unlink()


def _journal_names(target: Path, journal: Path, text: str) -> tuple[Path, Path]:
    """The new and the old copy the journal ``text`` names, checked to be ``target``'s
    temporary siblings."""
    try:
        doc = loads(text)
        new, old = target.parent / doc["new"], target.parent / doc["old"]
    except (ValueError, KeyError, TypeError) as err:
        raise OutputError(f"{journal}, left by an interrupted replace of {target}, cannot be "
                          f"read ({err}): check {target} and its hidden siblings, then "
                          "delete the journal") from err
    if not (_sibling_name(target, TMP).fullmatch(new.name)
            and _sibling_name(target, OLD).fullmatch(old.name)):
        raise OutputError(f"{journal} names files that are not {target}'s temporary siblings: "
                          "check them, then delete the journal")
    return new, old


def leftovers(target: Path | str) -> list[str]:
    """What interrupted writes left beside ``target`` that :func:`recover` did not resolve."""
    target = Path(os.path.abspath(target))
    if not target.name or len(os.fsencode(target.name)) > MAX_NAME_BYTES:
        return []
    found = []
    if journal_path(target).exists():
        found.append(f"{journal_path(target)}: a replace of {target} is in progress or was "
                     "interrupted")
    for path, pid in _siblings(target, TMP):
        found.append(f"{path}: the temporary output of a write of {target} "
                     + ("still running" if _writer_lives(path, pid) else "that was interrupted"))
    for path, _ in _siblings(target, OLD):
        found.append(f"{path}: a previous {target} kept by an interrupted replace; delete it "
                     "if the current one is right")
    return found
