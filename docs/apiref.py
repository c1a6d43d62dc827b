"""The API reference's Sphinx extension: cross-references resolved as Python resolves
the names, and dataclass signatures that Sphinx can parse.

A docstring names an object as its module sees it: ``:class:`ReplayError``` in a module
that imports it, ``:meth:`Mission.arrow``` through an imported class.  Sphinx finds only
names that are documented where it looks, so this extension looks a name that Sphinx
did not find up in the live module (or class) of the reference, and links the object's
documented home.  Names a module imports only inside a function or under
``TYPE_CHECKING`` (annotations such as ``"pd.DataFrame"``) resolve through the module's
import statements, read from its source; in an autosummary table, a summary's names are
those of the row's module.  A name that leads outside the documented packages (numpy,
pandas, the standard library), or to a private name, is shown without a link: no
inventory of other libraries is at hand offline, and private names are not documented.
A name that resolves to nothing, or to an undocumented public object of the packages,
is left to Sphinx, which warns (``nitpicky``; ``-W`` makes it an error).

Builtin type names (``str``, ``None``) are shown without a link before Sphinx looks them
up: its own search for a name it does not hold scans every object, for each of them.

A dataclass field with a ``default_factory`` has the default ``<factory>`` in the class
signature, which Sphinx cannot parse (it then splits the signature at every comma): it
is shown as the factory's call.
"""

import ast
import builtins
import dataclasses
import functools
import importlib
import inspect
import re
from types import ModuleType

from docutils import nodes
from sphinx import addnodes
from sphinx.ext.autosummary import autosummary_table
from sphinx.transforms.post_transforms import SphinxPostTransform

MISSING = object()


def attribute(owner: object, name: str) -> object:
    """``owner.name``, or :data:`MISSING`; a dataclass field without a default counts as
    an attribute (its class has no value for it)."""
    value = getattr(owner, name, MISSING)
    if value is MISSING and name in getattr(owner, "__annotations__", {}):
        return None
    return value


def qualified(obj: object) -> str | None:
    """``module.qualname`` of a module, class or function (a numba dispatcher's Python
    function), or None for any other value."""
    obj = getattr(obj, "py_func", obj)
    if isinstance(obj, ModuleType):
        return obj.__name__
    module, name = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    return f"{module}.{name}" if isinstance(module, str) and isinstance(name, str) else None


def lookup(dotted: str) -> tuple[object, str] | None:
    """The object named ``dotted`` (a module path, then attributes) and where it is
    defined (through the home of each module, class or function on the way), or None."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except Exception:  # any failure to import means: not a module of that name
            continue
        path = obj.__name__
        for part in parts[cut:]:
            obj = attribute(obj, part)
            if obj is MISSING:
                return None
            path = qualified(obj) or f"{path}.{part}"
        return obj, path
    return None


@functools.cache
def imported_names(module: str) -> dict[str, str]:
    """Every name the source of ``module`` imports, anywhere in it, and what it names."""
    try:
        tree = ast.parse(inspect.getsource(importlib.import_module(module)))
    except (ImportError, OSError, TypeError, SyntaxError):
        return {}
    names = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update((a.asname or a.name, a.name) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.update((a.asname or a.name, f"{node.module}.{a.name}") for a in node.names)
    return names


def summary_row(node) -> str | None:
    """The name in the first cell of the autosummary table row holding ``node``, if any."""
    parent, row = node.parent, None
    while parent is not None and not isinstance(parent, autosummary_table):
        row = parent if isinstance(parent, nodes.row) else row
        parent = parent.parent
    return row[0].astext() if parent is not None and row is not None else None


def candidates(node) -> list[str]:
    """The names the reference's target may mean, innermost scope first."""
    target = node["reftarget"].lstrip(".~")
    module, cls = node.get("py:module"), node.get("py:class")
    scopes = [f"{module}.{cls}"] if module and cls else []
    scopes += [module] if module else []
    row = summary_row(node)
    if row is not None:
        scopes.insert(0, f"{module}.{row}" if module else row)
    first, dot, rest = target.partition(".")
    imported = [imported_names(scope).get(first) for scope in scopes]
    return ([f"{scope}.{target}" for scope in scopes] + [target, f"builtins.{target}"]
            + [name + dot + rest for name in imported if name])


def documented_alias(domain, obj: object, target: str) -> str | None:
    """The documented name of a value imported into another module (a constant has no
    record of its home): the documented object of the same last name holding it."""
    last = target.rpartition(".")[2]
    for name in domain.objects:
        if name.rpartition(".")[2] == last:
            found = lookup(name)
            if found is not None and found[0] is obj:
                return name
    return None


def documented_package(name: str, packages: tuple[str, ...]) -> bool:
    """Whether ``name`` is in one of ``packages`` (dotted names, such as ``cptlogs``)."""
    return any(name == p or name.startswith(f"{p}.") for p in packages)


def resolve(app, env, node, contnode):
    """Sphinx's ``missing-reference`` handler for the Python domain."""
    if node.get("refdomain") != "py":
        return None
    domain = env.domains["py"]
    for name in candidates(node):
        found = lookup(name)
        if found is None:
            continue
        obj, target = found
        if not documented_package(target, app.config.api_packages) or "._" in target:
            return contnode
        if target not in domain.objects:
            target = documented_alias(domain, obj, target)
        if target is None:
            return None
        return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                   target, node, contnode)
    return None


class Builtins(SphinxPostTransform):
    """References to builtin names replaced by their text, before Sphinx's resolver."""

    default_priority = 5

    def run(self) -> None:
        for node in list(self.document.findall(addnodes.pending_xref)):
            if node.get("refdomain") == "py" and hasattr(builtins, node["reftarget"]):
                node.replace_self(node.children)


def factory_defaults(app, what, name, obj, options, signature, return_annotation):
    """Sphinx's ``autodoc-process-signature`` handler: ``<factory>`` defaults of a
    dataclass shown as the factory's call (``dict()``, ``NavSpec.default()``)."""
    if not signature or "<factory>" not in signature or not dataclasses.is_dataclass(obj):
        return None
    calls = iter(
        f"{f.default_factory.__qualname__}()"
        if re.fullmatch(r"[\w.]+", f.default_factory.__qualname__) else "..."
        for f in dataclasses.fields(obj)
        if f.init and f.default_factory is not dataclasses.MISSING)
    return re.sub("<factory>", lambda _: next(calls), signature), return_annotation


def setup(app):
    app.add_config_value("api_packages", (), "env")
    app.add_post_transform(Builtins)
    app.connect("missing-reference", resolve)
    app.connect("autodoc-process-signature", factory_defaults)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
