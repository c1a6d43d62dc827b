"""The registry of source-declaration methods: name -> :class:`~cptlogs.replay.method.Method`.

:data:`METHOD_MODULES` names each method's module without importing it: listing the
methods (``--help``) loads none of them, and :func:`get_method` imports only the module
of the method asked for.  Each module defines ``METHOD``; a new method is its module and
its line here.  The online dispatch, ``cptlogs/replay/dispatch.py``, is generated from
this registry (``python -m cptlogs.replay.methods``; a test fails while it is out of
date), and the compiled kernels' cache groups find every kernel module by themselves
(:func:`cptlogs.jit.cache.kernel_modules`); ``docs/declarers.md``.
"""

import functools
import importlib
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from cptlogs.errors import ReplayError

if TYPE_CHECKING:
    from cptlogs.replay.method import Method

METHOD_MODULES = {"siz_m": "cptlogs.replay.siz",
                  "upflow_cluster": "cptlogs.replay.upflow_cluster",
                  "likelihood": "cptlogs.replay.likelihood"}
"""Each method's name and the module holding its ``METHOD``, in the order methods are
listed."""
DEFAULT_METHOD = "siz_m"
"""The method ``declare``, ``sweep`` and the simulated vehicle use unless told."""
DISPATCH_PATH = Path(__file__).with_name("dispatch.py")
"""The generated online dispatch (:func:`dispatch_source`)."""


def method_names() -> tuple[str, ...]:
    """The registered methods' names (importing none of them)."""
    return tuple(METHOD_MODULES)


def get_method(name: str) -> "Method":
    """The method called ``name`` (importing its module alone); :class:`ReplayError`
    listing the known ones otherwise."""
    if name not in METHOD_MODULES:
        raise ReplayError(f"unknown declaration method {name!r}; known methods: "
                          f"{', '.join(METHOD_MODULES)}", option="method")
    method: Method = importlib.import_module(METHOD_MODULES[name]).METHOD
    if method.name != name:
        raise ValueError(f"{METHOD_MODULES[name]} defines method {method.name!r}, "
                         f"registered as {name!r}")
    return method


def methods() -> dict[str, "Method"]:
    """Every registered method by name, in :data:`METHOD_MODULES` order (imports them all)."""
    return {name: get_method(name) for name in METHOD_MODULES}


def method_of(params: object) -> "Method":
    """The registered method whose parameter type ``params`` is (importing the methods'
    modules in order until one is); :class:`ReplayError` when none is."""
    for name in METHOD_MODULES:
        method = get_method(name)
        if type(params) is method.params:
            return method
    raise ReplayError(f"{type(params).__name__} are not the parameters of a registered "
                      f"method ({', '.join(METHOD_MODULES)})")


@functools.cache
def online_ids() -> dict[str, int]:
    """Each online method's branch in the dispatch: its place among the online methods in
    :data:`METHOD_MODULES` order (imports them all)."""
    online = [name for name, method in methods().items() if method.online]
    return {name: i for i, name in enumerate(online)}


def dispatch_source() -> str:
    """The source of ``cptlogs/replay/dispatch.py`` for the registered methods: one
    ``if method_id == ID`` branch per online method, calling its ``online_kernel``'s
    ``online_step`` (numba caches a kernel only when no function is passed to it)."""
    online = {name: get_method(name).online_kernel for name in online_ids()}
    packages: dict[str, list[str]] = {}
    for module in online.values():
        package, _, leaf = module.rpartition(".")
        packages.setdefault(package, []).append(leaf)
    imports = "\n".join(f"from {package} import {', '.join(sorted(set(leaves)))}"
                        for package, leaves in sorted(packages.items()))
    branches = "".join(
        f"    if method_id == {online_ids()[name]}:  # {name}\n"
        f"        return {module.rpartition('.')[2]}.online_step(s, q, t_ns, hit, value, x, y, "
        "fe, fn)\n" for name, module in online.items())
    return _DISPATCH_TEMPLATE.format(imports=imports, branches=branches,
                                     decorator="@numba.njit(cache=True)")


_DISPATCH_TEMPLATE = '''"""The online dispatch: one compiled step for every online method.

Generated from the registry by ``python -m cptlogs.replay.methods``; do not edit.
A vehicle kernel (``cptlogs.sim.kernel``) and :func:`cptlogs.replay.online.replay_online` call
:func:`online_step` at every chem sample with the method's id
(:attr:`~cptlogs.replay.method.Method.online_id`).
"""

import numba

{imports}


{decorator}
def online_step(method_id, s, q, t_ns, hit, value, x, y, fe, fn):
    """Method ``method_id``'s step on one sample: time ``t_ns`` (int64 ns since t0),
    ``hit`` (value above the threshold), chem ``value``, measured position ``x``, ``y``
    (m) and flow ``fe``, ``fn`` (m/s).  Returns True on the method's first declaration."""
{branches}    return False
'''


if __name__ == "__main__":
    DISPATCH_PATH.write_text(dispatch_source(), encoding="utf-8")
    sys.stdout.write(f"wrote {DISPATCH_PATH}\n")
