"""Short jobs without numba's start-up: a compiled kernel run as its own Python code until
compiled code would pay for itself.

A fresh process pays about 0.4 s to run its first cached kernel, whatever the job:
numba sets up its compiler target, and its BLAS probe imports ``scipy.linalg``.  A replay
of a short mission then takes milliseconds.  :class:`Tiered` runs the kernel's own source,
its ``py_func``, in the interpreter (:func:`interpreted`: the kernels it calls are
interpreted too) while the work this process has interpreted stays within a budget.  After
that, or as soon as the compiled kernel is loaded anyway, it runs compiled.  The source is
the same; only what runs it differs.

Both tiers give the same numbers bit for bit only where the source means the same in
both.  The one known exception is ``math.hypot``: numba calls the C library's, CPython
has its own, and they differ in the last bit for about one pair in 500.  A tiered kernel
uses ``np.hypot`` instead, which is the C library's in both.  Interpreted, the kernel's
scalars are numpy's, which warn on overflow and invalid operations where compiled code is
silent: :class:`Tiered` silences them.  The tests run every tiered kernel both ways on the
same hostile inputs.
"""

from collections.abc import Callable
from types import CellType, FunctionType
from typing import Any

import numpy as np
from numba.core.dispatcher import Dispatcher

_INTERPRETED: dict[Dispatcher, FunctionType] = {}


def interpreted(kernel: Dispatcher) -> FunctionType:
    """``kernel``'s Python function, with every compiled kernel it calls (by a global
    name or from its closure) replaced by that kernel's own interpreted function,
    recursively, so that calling it compiles and loads nothing.  Made once per kernel."""
    if kernel in _INTERPRETED:
        return _INTERPRETED[kernel]
    source = kernel.py_func
    names = dict(source.__globals__)
    cells = tuple(CellType(interpreted(c.cell_contents))
                  if isinstance(c.cell_contents, Dispatcher) else c
                  for c in source.__closure__ or ())
    made = FunctionType(source.__code__, names, source.__name__, source.__defaults__,
                        cells or None)
    _INTERPRETED[kernel] = made  # before the callees: a kernel may call itself
    for name in source.__code__.co_names:
        if isinstance(names.get(name), Dispatcher):
            names[name] = interpreted(names[name])
    return made


class Tiered:
    """``kernel`` run interpreted or compiled, whichever costs this process less.

    ``budget``: the work (in the units the caller counts, see :meth:`__call__`) this
    process interprets before it runs the compiled kernel; ``before_compiled``: called
    before each compiled call (to refresh a stale cache and say that it compiles).
    """

    def __init__(self, kernel: Dispatcher, budget: float,
                 before_compiled: Callable[[], None]) -> None:
        self.kernel = kernel
        self.budget = budget
        self.before_compiled = before_compiled
        self.spent = 0.0

    def __call__(self, work: float, *args: Any) -> Any:
        """``kernel(*args)``: interpreted while the compiled kernel is not loaded and
        ``work`` (the caller's estimate of this call's cost) still fits in the budget
        with what was interpreted before, else compiled."""
        if not self.kernel.overloads and self.spent + work <= self.budget:
            self.spent += work
            with np.errstate(all="ignore"):
                return interpreted(self.kernel)(*args)
        self.before_compiled()
        return self.kernel(*args)
