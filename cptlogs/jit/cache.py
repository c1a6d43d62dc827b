"""Numba cache invalidation across files, for compiled kernels that call each other.

Numba keys each cached function (``cache=True``) on its own source file only: a
cached kernel that calls a function from another file keeps the old machine code
when that other file changes (the replay's and the simulator's kernels call
``cptlogs/replay/siz.py``).  :func:`refresh` hashes every source of a group of
kernel modules and, when the hash differs from the one stamped next to the
cache, flushes the cache of every compiled function in those modules, so they are
recompiled on their next call.  ``cptlogs.replay.announce_if_stale`` (before a
replay's first kernel) and ``sim/__init__.py`` call it once per process for their kernels, and
:func:`announce_compiling` says once per process that a group is being compiled.

A group is every kernel module of a package (:func:`kernel_modules`: ``cptlogs.replay``'s
for the replay, with ``sim``'s for the simulator), so a new kernel file needs no list; a
test walks every module and fails when a cached kernel that imports another file's
kernels is in no group holding both.  Flushing reads numba's ``Dispatcher._cache``, which
numba does not document: ``pyproject.toml`` pins numba to the minor version the tests run
on.
"""

import functools
import hashlib
import importlib
import importlib.util
import logging
import re
from pathlib import Path
from types import ModuleType

log = logging.getLogger(__name__)


COMPILE_TIMES = {"replay": "a few seconds", "simulator": "about 20 s"}
"""The kernel groups that announce their first compilation, and how long it takes."""


@functools.cache
def announce_compiling(group: str) -> None:
    """Log (once per process) that the ``group`` kernels are compiling and how long it takes."""
    log.info("compiling %s kernels, first run only (%s)", group, COMPILE_TIMES[group])


def sources_digest(names: tuple[str, ...]) -> str:
    """SHA-256 (hex) of the source files of the modules ``names``, in order (found
    without importing them)."""
    digest = hashlib.sha256()
    for name in names:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            raise ValueError(f"no source file for module {name!r}")
        digest.update(Path(spec.origin).read_bytes())
    return digest.hexdigest()


KERNEL_MARK = re.compile(r"^@numba\.njit\(", re.MULTILINE)
"""What marks a kernel module's source: a line decorating a function that numba compiles
(the project's one spelling of it)."""


def kernel_modules(package: str, directory: Path) -> tuple[str, ...]:
    """The modules of ``package`` (its ``directory``) whose source compiles a function,
    sorted by name; found by reading the files, importing none."""
    return tuple(sorted(f"{package}.{path.stem}" for path in directory.glob("*.py")
                        if KERNEL_MARK.search(path.read_text(encoding="utf-8"))))


def _caches(module: ModuleType) -> list:
    """The numba caches of the compiled functions ``module`` defines."""
    from numba.core.dispatcher import Dispatcher

    return [obj._cache  # type: ignore[attr-defined]  # numba's stubs omit the private cache
            for obj in vars(module).values()
            if isinstance(obj, Dispatcher) and obj.__module__ == module.__name__
            and obj._cache.cache_path]  # type: ignore[attr-defined]  # as above


def _stamp_dir(names: tuple[str, ...]) -> Path | None:
    """The cache directory of the first compiled function of the modules ``names``,
    importing them in order only until one defines one (``None`` when none does)."""
    for name in names:
        caches = _caches(importlib.import_module(name))
        if caches:
            return Path(caches[0].cache_path)
    return None


def refresh(names: tuple[str, ...]) -> bool:
    """Flush the numba caches of the named modules if any of their sources changed.

    Returns True when the caches were flushed.  Up to date (the usual case), it imports
    only the first of the modules holding a compiled function, and hashes the others'
    files.  An unwritable cache directory is logged and left alone (numba then compiles in
    memory or elsewhere anyway).
    """
    stamp_dir = _stamp_dir(names)
    if stamp_dir is None:
        return False
    digest = sources_digest(names)
    group = hashlib.sha256(" ".join(names).encode()).hexdigest()[:12]
    stamp = stamp_dir / f"kernel-sources-{group}.sha256"
    try:
        if stamp.read_text(encoding="ascii") == digest:
            return False
    except OSError:
        pass
    try:
        for name in names:
            for cache in _caches(importlib.import_module(name)):
                cache.flush()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest, encoding="ascii")
    except OSError as err:
        log.warning("cannot refresh the numba cache in %s: %s", stamp.parent, err)
        return False
    return True
