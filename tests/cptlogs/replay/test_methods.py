"""The registry: the online dispatch is generated from it and kept current."""

import dataclasses
import sys
import types

from cptlogs.replay import methods
from cptlogs.replay.siz import METHOD as SIZ


def test_the_online_dispatch_is_the_one_the_registry_generates():
    """``cptlogs/replay/dispatch.py`` is what ``python -m cptlogs.replay.methods`` writes
    for the methods registered now (regenerate it after registering a method)."""
    assert methods.DISPATCH_PATH.read_text(encoding="utf-8") == methods.dispatch_source()


def test_a_newly_registered_online_method_gets_its_branch(monkeypatch):
    """Registering a method with an online kernel is enough for the dispatch: it gets the
    next id and a branch calling its kernel's ``online_step``."""
    module = types.ModuleType("cptlogs.replay.fake_declarer")
    module.METHOD = dataclasses.replace(SIZ, name="fake", online_kernel="mypkg.fake_kernel")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(methods.METHOD_MODULES, "fake", module.__name__)
    methods.online_ids.cache_clear()
    try:
        assert methods.online_ids() == {"siz_m": 0, "upflow_cluster": 1, "likelihood": 2,
                                        "fake": 3}
        source = methods.dispatch_source()
        assert "from mypkg import fake_kernel\n" in source
        assert ("    if method_id == 3:  # fake\n        return fake_kernel.online_step(s, q, "
                "t_ns, hit, value, x, y, fe, fn)\n") in source
    finally:
        methods.online_ids.cache_clear()


def test_an_offline_method_has_no_branch():
    """A method without an online kernel is offline only: id -1, no branch."""
    offline = dataclasses.replace(SIZ, name="offline", online_kernel="")
    assert not offline.online and offline.online_id == -1
