"""Atomic outputs: write into a temporary sibling, rename into place when complete.

An interrupted writer leaves no half-written result, and an existing result is
never replaced unless the caller passes ``force=True``.
"""

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from cptlogs.errors import CptlogsError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_writable(target: Path, force: bool) -> None:
    """Raise if ``target`` exists and ``force`` is false."""
    if target.exists() and not force:
        raise CptlogsError(f"{target} already exists: pass --force to replace it")


@contextlib.contextmanager
def atomic_dir(target: Path | str, force: bool = False) -> Iterator[Path]:
    """Yield an empty temporary directory that replaces ``target`` when the block succeeds."""
    target = Path(target)
    check_writable(target, force)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; results are not
    try:
        yield tmp
        _replace(tmp, target, force)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def atomic_file(target: Path | str, force: bool = False) -> Iterator[Path]:
    """Yield a temporary file path that replaces ``target`` when the block succeeds."""
    target = Path(target)
    check_writable(target, force)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    os.chmod(tmp, 0o666 & ~_umask())
    try:
        yield tmp
        check_writable(target, force)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _replace(tmp: Path, target: Path, force: bool) -> None:
    check_writable(target, force)
    if not target.exists():
        os.rename(tmp, target)
        return
    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
    os.rmdir(old)
    os.rename(target, old)
    os.rename(tmp, target)
    if old.is_dir():
        shutil.rmtree(old)
    else:
        old.unlink()
