"""The registry of source-declaration methods: name -> :class:`~cptlogs.replay.method.Method`.

:data:`METHOD_MODULES` names each method's module without importing it: listing the
methods (``--help``) loads none of them, and :func:`get_method` imports only the module
of the method asked for.  Each module defines ``METHOD``; a new method adds its name and
module here, and, to fly online, its modules to :data:`ONLINE_MODULES` and its branch to
``cptlogs.replay.online`` (``docs/declarers.md``).
"""

import importlib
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
ONLINE_MODULES = ("cptlogs.replay.lcdp", "cptlogs.replay.lcdpmethod", "cptlogs.replay.siz",
                  "cptlogs.replay.upflow_cluster", "cptlogs.replay.likelihood_kernel",
                  "cptlogs.replay.likelihood", "cptlogs.replay.online")
"""Every module the online step (``cptlogs.replay.online``) is compiled from (the
replay's and the simulator's kernels' cache refresh, ``cptlogs.jitcache``): a method
module with an online step is listed here."""


def method_names() -> tuple[str, ...]:
    """The registered methods' names (importing none of them)."""
    return tuple(METHOD_MODULES)


def get_method(name: str) -> "Method":
    """The method called ``name`` (importing its module alone); :class:`ReplayError`
    listing the known ones otherwise."""
    if name not in METHOD_MODULES:
        raise ReplayError(f"unknown declaration method {name!r}; known methods: "
                          f"{', '.join(METHOD_MODULES)}", option="method")
    method = importlib.import_module(METHOD_MODULES[name]).METHOD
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
