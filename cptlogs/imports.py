"""Imports made when they are needed: objects named ``"module:attribute"``, and optional
dependencies with the extra that installs them.

Tables of commands, writers and output kinds name what they point to as
``"module:attribute"`` (:func:`attribute`), so listing them (a command line's help)
imports nothing heavy and each object's module is imported only when it is used.
Readers and writers import their optional packages when they run (so a missing extra
costs nothing until it is needed) through :func:`optional_module`, which turns an
``ImportError`` into a :class:`~cptlogs.errors.MissingExtraError` naming the extra to
install.
"""

import importlib
from types import ModuleType
from typing import Any

from cptlogs.errors import MissingExtraError


def attribute(name: str) -> Any:
    """The object ``name`` (``"package.module:attribute"``) names, importing its module."""
    module, _, attr = name.partition(":")
    return getattr(importlib.import_module(module), attr)


def optional_module(name: str, package: str, extra: str, purpose: str) -> ModuleType:
    """The module ``name`` (dotted) of the optional ``package``; without it, a
    :class:`MissingExtraError` saying that ``purpose`` needs ``cptlogs[extra]``."""
    try:
        importlib.import_module(name.partition(".")[0])  # as ``from top import sub`` does
        return importlib.import_module(name)
    except ImportError as err:
        raise MissingExtraError(package, extra, purpose) from err
