"""Replay of source declaration: LCDPs (``lcdp``), the declarer interface (``method``,
``methods``, ``online``), the methods (``siz``: siz_m, ``upflow_cluster``, ``likelihood``),
one mission (``declare``) and parameter sweeps (``sweep``); see ``docs/algorithm.md`` and
``docs/declarers.md``.

Importing the package loads no method and no numba: a replay calls
:func:`announce_if_stale` before its first kernel, which makes sure no compiled kernel is
stale (:mod:`cptlogs.jit.cache`) and says so when they compile.
"""

import functools
from pathlib import Path


@functools.cache
def kernel_modules() -> tuple[str, ...]:
    """The modules the replay's compiled kernels are built from (every module of this
    package that compiles a function: :func:`cptlogs.jit.cache.kernel_modules`)."""
    from cptlogs.jit.cache import kernel_modules as find

    return find(__name__, Path(__file__).parent)


@functools.cache
def kernels_stale() -> bool:
    """True when this process found no up-to-date compiled replay kernels in numba's cache
    (a fresh install, or a changed source; they are then flushed): the first declare or
    sweep compiles them.  Checked once per process, on first call."""
    from cptlogs.jit.cache import refresh

    return refresh(kernel_modules())


def announce_if_stale() -> None:
    """Refresh the kernels' cache if stale (:func:`kernels_stale`) and then say once on the
    log, before the first kernel call, that the kernels are compiling."""
    if kernels_stale():
        from cptlogs.jit.cache import announce_compiling

        announce_compiling("replay")
