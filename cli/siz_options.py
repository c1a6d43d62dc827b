"""The declarer options of ``cptlogs declare`` (``--method --param`` and the SIZ_M options
``--eps --n-dec --n-m --n-ini --lam --threshold --estimate``), attached unchanged to
``plot map``, ``plot lcdp`` and ``report`` so the figures show exactly what ``declare``
with the same options gives, and how they become a method and its parameters;
``report`` takes ``--method`` repeatable, as ``compare`` does (:func:`report_options`,
:func:`replays`).  The replay is imported when a command runs: the help needs only the
defaults."""

from typing import TYPE_CHECKING, Any, Literal, overload

import click

from cptlogs.cli.declarer_options import (
    DeclarerOptionError,
    method_option,
    param_flags,
    param_option,
    parse_method,
    parse_params,
)
from cptlogs.cli.hints import name_flags, option_flag
from cptlogs.replay.methods import DEFAULT_METHOD, get_method
from cptlogs.replay.sizparams import ESTIMATES, SizParams

if TYPE_CHECKING:
    from cptlogs.dataset import Mission
    from cptlogs.replay.declare import Declaration
    from cptlogs.replay.method import Method

SIZ_FIELDS = {"eps": "eps_m", "n_dec": "n_dec", "n_m": "n_m", "n_ini": "n_ini",
              "estimate": "estimate"}
"""The SIZ_M-only options (their Python names) and the ``siz_m`` parameters they set."""
SHARED_FIELDS = {"lam": "lam_s", "threshold": "threshold"}
"""Options for any method that has the parameter."""
NAMES = ("method", "param", *SIZ_FIELDS, *SHARED_FIELDS)


def declarer_options(command: click.Command) -> click.Command:
    """The SIZ_M options (their defaults shown from :class:`SizParams`), ``--method`` and
    ``--param`` (use above ``@...command``)."""
    d = SizParams()
    options = [
        method_option(), param_option(),
        click.option("--eps", type=float,
                     help=f"SIZ box diagonal to declare, m.  [default: {d.eps_m:g}]"),
        click.option("--n-dec", type=int,
                     help=f"Most up-flow LCDPs in the box.  [default: {d.n_dec}]"),
        click.option("--n-m", type=int, help=f"Most recent LCDPs kept.  [default: {d.n_m}]"),
        click.option("--n-ini", type=int,
                     help=f"LCDPs needed before evaluating.  [default: {d.n_ini}]"),
        click.option("--lam", type=float,
                     help=f"Plume-loss wait lambda, s.  [default: {d.lam_s:g}]"),
        click.option("--threshold", type=float,
                     help="Hit threshold, V  [default: the mission's, 0.2 V in the samples]."),
        click.option("--estimate", type=click.Choice(ESTIMATES),
                     help="Declared position: the mean of the n-dec LCDPs in the SIZ box, or "
                          f"the most up-flow of them.  [default: {d.estimate}]"),
    ]

    holder = click.Command("holder")
    for option in reversed(options):
        option(holder)
    first = sum(isinstance(p, click.Argument) for p in command.params)
    command.params[first:first] = reversed(holder.params)
    return command


def siz_options(command: click.Command) -> click.Command:
    """Add the declare command's declarer options to ``command`` (use above ``@...command``)."""
    from cptlogs.cli.replay import declare

    command.params.extend(p for p in declare.params if p.name in NAMES)
    return command


def report_options(command: click.Command) -> click.Command:
    """The declare command's declarer options with ``--method`` repeatable, each
    ``NAME[:KEY=VALUE,...]`` as for ``compare`` (use above ``@...command``)."""
    from cptlogs.cli.replay import declare

    command.params.extend(p for p in declare.params if p.name in NAMES and p.name != "method")
    command.params.append(click.Option(
        ["--method", "methods"], multiple=True, metavar="NAME[:KEY=VALUE,...]",
        help="Declaration method (repeatable: several are layers of the replay, each with "
             "the parameters given after its name; cptlogs declare --help lists them)  "
             f"[default: {DEFAULT_METHOD}, or a simulated mission's own]."))
    return command


def replays(mission: "Mission", methods: tuple[str, ...] = (), **options: Any
            ) -> "list[Declaration] | None":
    """The replays ``report`` asks for: with one ``--method`` (or none) the one
    :func:`replay` of the declare options (its ``KEY=VALUE`` as ``--param``); with several,
    each as ``compare`` replays it (exactly its parameters, ``--param`` and the SIZ options
    not allowed); ``None`` when the mission lacks a stream the replay needs."""
    from cptlogs.replay.compare import prepare_methods
    from cptlogs.replay.lcdp import REQUIRED_STREAMS

    specs = [parse_method(text) for text in methods]
    if len(specs) <= 1:
        spec = specs[0] if specs else None
        param = (*options.pop("param"), *(f"{k}={v}" for k, v in
                                          (spec.params.items() if spec else ())))
        result = replay(mission, method=spec.name if spec else None, param=param, **options)
        return None if result is None else [result]
    given = [option_flag(o) for o, v in options.items() if v not in (None, ())]
    if given:
        raise DeclarerOptionError(f"{', '.join(given)} with several --method: give each "
                                  "method its parameters as --method NAME:KEY=VALUE,...")
    name_flags({key: "--method" for spec in specs for key in spec.params})
    prepared = prepare_methods(specs)
    if not set(REQUIRED_STREAMS) <= set(mission.streams):
        return None
    return [method.replay(mission) for method in prepared]


def field_of(option: str) -> str:
    """The parameter a SIZ or shared option (its Python name) sets."""
    return SIZ_FIELDS.get(option) or SHARED_FIELDS[option]


def option_values(method: "Method", param: tuple[str, ...], **options: Any) -> dict[str, Any]:
    """The parameter values the options give ``method`` (texts from ``--param``; all
    texts for a sweep), by parameter name; a SIZ_M option for another method, an option
    ``method`` lacks or one parameter given twice is a :class:`DeclarerOptionError`.
    Errors about a parameter then hint at its option (:func:`cptlogs.cli.hints.name_flags`):
    ``--param NAME`` when given so, else the option of its own the command has."""
    values: dict[str, Any] = dict(parse_params(param))
    fields = method.field_defaults()
    name_flags({**param_flags(method, values),
                **{field_of(option): option_flag(option) for option in options
                   if (option in SHARED_FIELDS or method.name == DEFAULT_METHOD)
                   and field_of(option) in fields and field_of(option) not in values}})
    for option, value in options.items():
        if value is None:
            continue
        name = field_of(option)
        flag = option_flag(option)
        if (option in SIZ_FIELDS and method.name != DEFAULT_METHOD) or name not in fields:
            raise DeclarerOptionError(f"{flag} is not an option of method {method.name}; "
                                      f"its parameters ({', '.join(fields)}) go in --param")
        if name in values:
            raise DeclarerOptionError(f"{flag} and --param {name} both set {name}")
        values[name] = value
    return values


def resolve(mission: "Mission", method: str | None, param: tuple[str, ...],
            **options: Any) -> tuple["Method", Any]:
    """The method and parameters the options ask for on ``mission``: a simulated
    mission's own recorded declarer and parameters when ``method`` is not given or names
    it, else the method's defaults; the options' values over them."""
    from cptlogs.replay.declare import recorded_declarer

    recorded = recorded_declarer(mission)
    if recorded is not None and method in (None, recorded[0].name):
        chosen, base = recorded
    else:
        chosen, base = get_method(method or DEFAULT_METHOD), None
    return chosen, chosen.make_params(option_values(chosen, param, **options), base)


@overload
def replay(mission: "Mission", required: Literal[True], **options: Any) -> "Declaration": ...
@overload
def replay(mission: "Mission", required: bool = False,
           **options: Any) -> "Declaration | None": ...
def replay(mission: "Mission", required: bool = False,
           **options: Any) -> "Declaration | None":
    """The declarer the options ask for, replayed; ``None`` when the mission lacks a
    stream for it, unless ``required`` (then the replay's own error)."""
    from cptlogs.replay.declare import declare as run_declare
    from cptlogs.replay.declare import declare_if_possible

    method, params = resolve(mission, **options)
    if required:
        return run_declare(mission, method, params)
    return declare_if_possible(mission, method, params)
