"""Optional dependencies: importing one, or saying which extra installs it.

Readers and writers import their optional packages when they run (so a missing
extra costs nothing until it is needed) through :func:`optional_module`, which
turns an ``ImportError`` into a :class:`~cptlogs.errors.MissingExtraError` naming
the extra to install.
"""

import importlib
from types import ModuleType

from cptlogs.errors import MissingExtraError


def optional_module(name: str, package: str, extra: str, purpose: str) -> ModuleType:
    """The module ``name`` (dotted) of the optional ``package``; without it, a
    :class:`MissingExtraError` saying that ``purpose`` needs ``cptlogs[extra]``."""
    try:
        importlib.import_module(name.partition(".")[0])  # as ``from top import sub`` does
        return importlib.import_module(name)
    except ImportError as err:
        raise MissingExtraError(package, extra, purpose) from err
