"""Numba cache invalidation across files, for compiled kernels that call each other.

Numba keys each cached function (``cache=True``) on its own source file only: a
cached kernel that calls a function from another file keeps the old machine code
when that other file changes (the replay's and the simulator's kernels call
``cptlogs/replay/siz.py``).  :func:`refresh` hashes every source of a group of
kernel modules and, when the hash differs from the one stamped next to the
cache, flushes the cache of every compiled function in those modules, so they are
recompiled on their next call.  ``cptlogs/replay/__init__.py`` and
``sim/__init__.py`` call it once per process for their kernels, and
:func:`announce_compiling` says once per process that a group is being compiled.
"""

import functools
import hashlib
import importlib
import logging
from pathlib import Path
from types import ModuleType

from numba.core.dispatcher import Dispatcher

log = logging.getLogger(__name__)


COMPILE_TIMES = {"replay": "a few seconds", "simulator": "about 20 s"}
"""The kernel groups that announce their first compilation, and how long it takes."""


@functools.cache
def announce_compiling(group: str) -> None:
    """Log (once per process) that the ``group`` kernels are compiling and how long it takes."""
    log.info("compiling %s kernels, first run only (%s)", group, COMPILE_TIMES[group])


def sources_digest(modules: list[ModuleType]) -> str:
    """SHA-256 (hex) of the source files of ``modules``, in order."""
    digest = hashlib.sha256()
    for module in modules:
        digest.update(Path(module.__file__).read_bytes())
    return digest.hexdigest()


def refresh(names: tuple[str, ...]) -> bool:
    """Flush the numba caches of the named modules if any of their sources changed.

    Returns True when the caches were flushed.  An unwritable cache directory is
    logged and left alone (numba then compiles in memory or elsewhere anyway).
    """
    modules = [importlib.import_module(name) for name in names]
    caches = [obj._cache for m in modules for obj in vars(m).values()
              if isinstance(obj, Dispatcher) and obj.__module__ == m.__name__
              and obj._cache.cache_path]
    if not caches:
        return False
    digest = sources_digest(modules)
    group = hashlib.sha256(" ".join(names).encode()).hexdigest()[:12]
    stamp = Path(caches[0].cache_path) / f"kernel-sources-{group}.sha256"
    try:
        if stamp.read_text(encoding="ascii") == digest:
            return False
    except OSError:
        pass
    try:
        for cache in caches:
            cache.flush()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest, encoding="ascii")
    except OSError as err:
        log.warning("cannot refresh the numba cache in %s: %s", stamp.parent, err)
        return False
    return True
