"""The API reference's extension (docs/apiref.py) resolves a docstring's names as Python
does, on a module written here, and rewrites the dataclass defaults Sphinx cannot parse."""

import importlib.util
import json
import sys
import textwrap
from pathlib import Path

import pytest
from docutils import nodes
from sphinx import addnodes
from sphinx.ext.autosummary import autosummary_table

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def apiref():
    spec = importlib.util.spec_from_file_location("apiref", ROOT / "docs" / "apiref.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def pkg(tmp_path, monkeypatch):
    """A package ``refpkg`` whose module ``mod`` imports under aliases, in a function
    and under ``TYPE_CHECKING``."""
    (tmp_path / "refpkg").mkdir()
    (tmp_path / "refpkg" / "__init__.py").write_text("")
    (tmp_path / "refpkg" / "mod.py").write_text(textwrap.dedent("""
        import json as js
        from dataclasses import dataclass
        from typing import TYPE_CHECKING

        if TYPE_CHECKING:
            from collections import OrderedDict

        LIMIT = 3

        @dataclass
        class Point:
            x: float
            y: float = 0.0

        def late():
            from decimal import Decimal
            return Decimal
        """))
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "refpkg.mod"
    for name in ("refpkg.mod", "refpkg"):
        sys.modules.pop(name, None)


def test_a_name_leads_through_modules_to_where_it_is_defined(apiref, pkg):
    assert apiref.lookup(f"{pkg}.js.dumps") == (json.dumps, "json.dumps")
    assert apiref.lookup(f"{pkg}.LIMIT") == (3, f"{pkg}.LIMIT")
    assert apiref.lookup(f"{pkg}.Point.y") == (0.0, f"{pkg}.Point.y")
    assert apiref.lookup(f"{pkg}.Point.x") == (None, f"{pkg}.Point.x")  # a field, no default


def test_a_name_that_is_not_there_resolves_to_nothing(apiref, pkg):
    assert apiref.lookup(f"{pkg}.Lmit") is None
    assert apiref.lookup(f"{pkg}.Point.z") is None
    assert apiref.lookup("refpkg.nomodule.LIMIT") is None


def test_names_imported_in_a_function_or_for_type_checking_are_candidates(apiref, pkg):
    def candidates(target, **context):
        return apiref.candidates(addnodes.pending_xref(reftarget=target, **context))

    assert apiref.imported_names(pkg) == {
        "js": "json", "dataclass": "dataclasses.dataclass", "TYPE_CHECKING":
        "typing.TYPE_CHECKING", "OrderedDict": "collections.OrderedDict",
        "Decimal": "decimal.Decimal"}
    assert candidates("OrderedDict", **{"py:module": pkg}) == [
        f"{pkg}.OrderedDict", "OrderedDict", "builtins.OrderedDict",
        "collections.OrderedDict"]
    assert candidates("x", **{"py:module": pkg, "py:class": "Point"})[:2] == [
        f"{pkg}.Point.x", f"{pkg}.x"]
    assert candidates("str") == ["str", "builtins.str"]


def test_a_summary_in_an_autosummary_table_speaks_from_its_row(apiref):
    xref = addnodes.pending_xref(reftarget="check_replay_of")
    row = nodes.row("", nodes.entry("", nodes.paragraph(text="replayed")),
                    nodes.entry("", nodes.paragraph("", "", xref)))
    autosummary_table("", "", nodes.table("", nodes.tgroup("", nodes.tbody("", row))))
    assert apiref.summary_row(xref) == "replayed"
    assert apiref.summary_row(addnodes.pending_xref(reftarget="x")) is None


def test_package_membership_is_by_dotted_prefix(apiref):
    assert apiref.documented_package("cptlogs.sim.run", ("cptlogs",))
    assert apiref.documented_package("cptlogs", ("cptlogs",))
    assert not apiref.documented_package("cptlogsx.run", ("cptlogs",))
    assert not apiref.documented_package("cptlogs.run", ("cptlogs.sim",))


def test_factory_defaults_are_shown_as_the_factory_call(apiref):
    from dataclasses import dataclass, field

    @dataclass
    class Box:
        a: int
        tags: list = field(default_factory=list)
        hidden: dict = field(default_factory=dict, init=False)
        made: object = field(default_factory=lambda: 1)

    signature = "(a: int, tags: list = <factory>, made: object = <factory>)"
    assert apiref.factory_defaults(None, "class", "Box", Box, {}, signature, None) == (
        "(a: int, tags: list = list(), made: object = ...)", None)
    assert apiref.factory_defaults(None, "class", "Box", Box, {}, "(a: int)", None) is None
