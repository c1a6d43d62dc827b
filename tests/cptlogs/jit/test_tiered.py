"""Tiered kernels: interpreted (nothing compiled or loaded) within the budget, compiled
after it or once loaded, with the kernels they call interpreted too."""

import math

import numba
import numpy as np
import pytest

from cptlogs.jit.tiered import Tiered, interpreted


def kernels():
    """A fresh pair (not cached, never compiled): ``outer`` calls ``inner``."""

    @numba.njit
    def inner(a):
        return a * 2.0

    @numba.njit
    def outer(values):
        total = 0.0
        for v in values:
            total += inner(v)
        return total

    return inner, outer


def test_interpreted_runs_the_source_and_compiles_nothing():
    inner, outer = kernels()
    assert interpreted(outer)(np.array([1.0, 2.5])) == 7.0
    assert not outer.overloads and not inner.overloads
    assert outer(np.array([1.0, 2.5])) == 7.0  # the compiled kernel agrees (so it can fail)
    assert outer.overloads and inner.overloads


def test_interpreted_functions_are_made_once_per_kernel():
    _, outer = kernels()
    assert interpreted(outer) is interpreted(outer)


def test_a_kernel_defined_at_module_level_keeps_its_module_globals():
    # siz.evaluate_all calls siz_evaluate_box and box_corners by their global names
    from cptlogs.replay import siz

    slow = interpreted(siz.evaluate_all)
    assert slow.__globals__["siz_evaluate_box"] is interpreted(siz.siz_evaluate_box)
    assert slow.__globals__["np"] is np and slow.__globals__["math"] is math
    assert isinstance(siz.evaluate_all, numba.core.dispatcher.Dispatcher)  # left alone


def test_within_the_budget_it_interprets_then_compiles():
    calls = []
    _, outer = kernels()
    tiered = Tiered(outer, budget=10.0, before_compiled=lambda: calls.append("compiled"))
    values = np.array([1.0, 2.0])
    assert tiered(6.0, values) == 6.0
    assert tiered(4.0, values) == 6.0  # exactly the budget: still interpreted
    assert not outer.overloads and calls == [] and tiered.spent == 10.0
    assert tiered(0.5, values) == 6.0  # over it: compiled
    assert outer.overloads and calls == ["compiled"]


def test_a_call_too_large_for_the_budget_compiles_at_once():
    _, outer = kernels()
    tiered = Tiered(outer, budget=10.0, before_compiled=lambda: None)
    assert tiered(11.0, np.array([1.0])) == 2.0
    assert outer.overloads and tiered.spent == 0.0


def test_once_compiled_code_is_loaded_small_calls_use_it():
    _, outer = kernels()
    outer(np.array([1.0]))
    tiered = Tiered(outer, budget=1e9, before_compiled=lambda: None)
    tiered(1.0, np.array([1.0]))
    assert tiered.spent == 0.0


def test_the_interpreted_tier_is_as_silent_as_compiled_code():
    # numpy's scalars warn on inf - inf where compiled code does not
    @numba.njit
    def difference(a):
        return a[0] - a[1]

    tiered = Tiered(difference, budget=1.0, before_compiled=lambda: None)
    with np.errstate(all="raise"):
        assert math.isnan(tiered(1.0, np.array([np.inf, np.inf])))
        with pytest.raises(FloatingPointError, match="invalid"):
            interpreted(difference)(np.array([np.inf, np.inf]))
