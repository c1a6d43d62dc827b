"""``--method NAME`` and ``--param NAME=VALUE``: choosing a declaration
method and its parameters on the command line (``declare``, ``sweep``, ``sim run``,
``sim montecarlo``; ``docs/declarers.md``), and the repeatable ``--method
NAME[:KEY=VALUE,...]`` of ``compare`` and ``report`` (:func:`parse_method`)."""

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any, TypeVar

import click

from cptlogs.cli.hints import name_flags
from cptlogs.errors import CptlogsError
from cptlogs.replay.methods import DEFAULT_METHOD, get_method, method_names

if TYPE_CHECKING:
    from cptlogs.replay.compare import MethodSpec


class DeclarerOptionError(CptlogsError):
    """A ``--method`` / ``--param`` / SIZ option combination that names no parameter set."""


def parse_param(text: str) -> tuple[str, str]:
    """``NAME=VALUE`` as ``(NAME, VALUE)``."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise DeclarerOptionError(f"--param {text!r}: expected NAME=VALUE, e.g. radius_m=3")
    return name.strip(), value.strip()


def parse_params(texts: tuple[str, ...]) -> dict[str, str]:
    """Every ``--param NAME=VALUE`` by name; a name given twice is an error."""
    values: dict[str, str] = {}
    for text in texts:
        name, value = parse_param(text)
        if name in values:
            raise DeclarerOptionError(f"--param {name} is given twice")
        values[name] = value
    return values


def parse_method(text: str) -> "MethodSpec":
    """``NAME`` or ``NAME:KEY=VALUE,KEY=VALUE`` as a :class:`MethodSpec` (values as text)."""
    from cptlogs.replay.compare import MethodSpec

    name, _, rest = text.partition(":")
    params = {}
    for item in filter(None, (p.strip() for p in rest.split(","))):
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise click.BadParameter(f"{text!r}: expected NAME or NAME:KEY=VALUE,... "
                                     "e.g. siz_m:eps_m=3,n_dec=4", param_hint="--method")
        params[key.strip()] = value.strip()
    return MethodSpec(name.strip(), params)


def param_flags(method: Any, given: dict[str, str]) -> dict[str, str]:
    """``--param NAME`` as the flag of each parameter of ``method`` (a
    :class:`~cptlogs.replay.method.Method`) and each name ``given`` by ``--param``."""
    return {name: f"--param {name}" for name in (*method.field_defaults(), *given)}


def method_option(flag: str = "--method", default_text: str | None = None) -> Any:
    """The ``--method`` option: a registered method's name."""
    default_text = default_text or f"{DEFAULT_METHOD}, or a simulated mission's own"
    return click.option(flag, "method", metavar="NAME",
                        help=f"Declaration method: {', '.join(method_names())}  "
                             f"[default: {default_text}].")


def param_option(help_text: str = "A parameter of the method, NAME=VALUE; repeatable "
                 "(see docs/declarers.md)  [default: the method's defaults, or a "
                 "simulated mission's own].") -> Any:
    """The repeatable ``--param NAME=VALUE`` option."""
    return click.option("--param", "param", multiple=True, metavar="NAME=VALUE", help=help_text)


Decorated = TypeVar("Decorated", bound=Callable[..., Any] | click.Command)
"""A command or the function a command is made of (what click's option decorators take)."""


def sim_declarer_options(command: Decorated) -> Decorated:
    """``--method NAME`` (``--declarer`` before: :mod:`cptlogs.cli.spelling`) and ``--param
    NAME=VALUE`` of ``sim run`` and ``sim montecarlo``."""
    command = param_option("A parameter of the declarer, NAME=VALUE; repeatable "
                           "(see docs/declarers.md)  [default: the parameters'].")(command)
    return method_option("--method", "the parameters' declarer, siz_m")(command)


def sim_params(params_file: Any, t_max: float | None, method: str | None,
               param: tuple[str, ...]) -> Any:
    """The :class:`cptlogs.sim.params.SimParams` of ``sim run`` and ``sim montecarlo``: those of
    ``--params`` (default docs/simulator.md's), ``--t-max`` over them, flying the
    declarer of :func:`with_declarer`.  Errors about a ``siz_m`` parameter (the
    ``[siz]`` table) hint ``--param NAME``."""
    from cptlogs.sim.params import SimParams, load_params

    name_flags(param_flags(get_method(DEFAULT_METHOD), {}))
    params = load_params(params_file) if params_file else SimParams()
    if t_max is not None:
        params = replace(params, t_max_s=t_max)
    return with_declarer(params, method, param)


def with_declarer(params: Any, method: str | None, param: tuple[str, ...]) -> Any:
    """``params`` (:class:`cptlogs.sim.params.SimParams`) flying ``method`` (default: its own)
    with the ``--param`` values over its ``declarer_params`` (those of the same method
    only); checked by :meth:`SimParams.declarer_spec`."""
    if method is None and not param:
        return params
    name = method or params.declarer
    chosen = get_method(name)
    given = parse_params(param)
    name_flags(param_flags(chosen, given))
    base = dict(params.declarer_params) if name == params.declarer else {}
    values = {**base, **given}
    typed = chosen.params_json(chosen.make_params(values))
    return replace(params, declarer=name,
                   declarer_params={k: typed[k] for k in values})
