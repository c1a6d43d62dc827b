"""Hypothesis-generated options of ``ingest``, ``declare``, ``sweep`` and ``sim run``."""

import shutil

import pytest
from fuzzkit import strategies
from fuzzkit.contract import Case, check
from fuzzkit.small import write_small_mcap
from hypothesis import example, given, settings

SIM_TIMEOUT_S = 90.0
"""A 60 s mission takes a few seconds; the first run also compiles the simulator."""


@pytest.fixture(scope="session")
def small_dataset(worker, tmp_path_factory):
    """The small MCAP log ingested once, for declare and sweep."""
    work = tmp_path_factory.mktemp("small")
    log = write_small_mcap(work / "log.mcap", {"origin_lat": "36.0", "origin_lon": "-75.0"})
    outcome = worker.run(["ingest", log, "-o", work / "mission"], work)
    assert outcome.exit_code == 0, outcome
    return work / "mission"


@given(options=strategies.ingest_options())
def test_ingest_options(options, worker, tmp_path_factory):
    """``ingest`` with generated ``--origin`` / ``--mission-id``."""
    work = tmp_path_factory.mktemp("case")
    log = write_small_mcap(work / "log.mcap")
    check(worker, Case("hypothesis ingest options", repr(options),
                       ["ingest", log, *options, "-o", work / "out"], work,
                       output=work / "out"))


@example(options=["--lam", "1e10"])
@example(options=["--n-m", str(10**30)])
@given(options=strategies.declare_options())
def test_declare_options(options, worker, small_dataset, tmp_path_factory):
    """``declare`` on a dataset with generated SIZ_M options, writing its evaluations."""
    work = tmp_path_factory.mktemp("case")
    shutil.copytree(small_dataset, work / "mission")
    check(worker, Case("hypothesis declare options", repr(options),
                       ["declare", work / "mission", *options, "-o", work / "out"], work,
                       output=work / "out", dataset=False))


@given(options=strategies.sweep_options())
def test_sweep_options(options, worker, small_dataset, tmp_path_factory):
    """``sweep`` with generated grids."""
    work = tmp_path_factory.mktemp("case")
    shutil.copytree(small_dataset, work / "mission")
    check(worker, Case("hypothesis sweep options", repr(options),
                       ["sweep", work / "mission", *options, "-o", work / "out.parquet"], work,
                       output=work / "out.parquet", dataset=False))


@settings(max_examples=max(3, settings().max_examples // 3))
@example(options=["--seed", str(2**70)])
@example(options=["--t-max", "1e9"])
@given(options=strategies.sim_options())
def test_sim_options(options, worker, tmp_path_factory):
    """``sim run`` with a generated seed, time limit, snapshots and origin (short missions)."""
    work = tmp_path_factory.mktemp("case")
    check(worker, Case("hypothesis sim options", repr(options),
                       ["sim", "run", "--t-max", "60", *options, "-o", work / "out"], work,
                       output=work / "out"), timeout_s=SIM_TIMEOUT_S)
