"""Monte Carlo faults: edited or damaged parts, worker processes killed with SIGKILL, limits.

The campaigns are tiny (10 s missions); where no process is needed they run in this
process (:class:`InProcess`).  Workers are killed for real: :func:`die_on` replaces the
campaign's task and sends SIGKILL to its own process when it is handed a doomed seed.
"""

import functools
import logging
import os
import signal
import socket
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.sim import montecarlo
from cptlogs.sim.errors import SimError
from cptlogs.sim.montecarlo import (
    CHECKSUM_KEY,
    MAX_RUNS,
    LocalExecutor,
    open_campaign,
    records_digest,
    run_batch,
    run_campaign,
    warm_up,
)
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import MAX_SEED

PARAMS = replace(SimParams(), t_max_s=10.0, spinup_s=10.0, start_x_m=45.0, start_y_m=-10.0)
RUNS = 6


def die_on(doomed: int, marker_dir: str, deaths: int, params, seeds, observe, missions):
    """The campaign's task, except that the worker running seed ``doomed`` kills itself
    (SIGKILL), ``deaths`` times in all (counted with files in ``marker_dir``)."""
    if doomed in seeds:
        for i in range(deaths):
            try:
                os.close(os.open(Path(marker_dir) / f"death-{i}", os.O_CREAT | os.O_EXCL))
            except FileExistsError:
                continue
            os.kill(os.getpid(), signal.SIGKILL)
    return run_batch(params, seeds, observe, missions)


class InProcess:
    """An executor running the tasks one after the other in this process."""

    workers = 1
    shares_local_cache = False

    def imap_unordered(self, fn, tasks, stop=None):
        for task in tasks:
            yield fn(*task)


@pytest.fixture(scope="module")
def expected():
    """The per-run table computed in this process, without any executor."""
    return run_batch(PARAMS, range(RUNS), False, None).to_pandas()


def doom(monkeypatch, tmp_path, seed: int, deaths: int) -> None:
    """Make the worker that gets ``seed`` kill itself, ``deaths`` times in all."""
    # spawned workers find this module by name on the sys.path they inherit
    monkeypatch.syspath_prepend(str(Path(__file__).parents[__name__.count(".")]))
    monkeypatch.setattr(montecarlo, "run_batch",
                        functools.partial(die_on, seed, str(tmp_path), deaths))


def test_edited_and_damaged_parts_are_simulated_again(tmp_path, expected, caplog):
    path = tmp_path / "mc"
    first = run_campaign(path, PARAMS, runs=RUNS, executor=InProcess(), batch_size=3)
    pd.testing.assert_frame_equal(first.table, expected)
    # a part written by this campaign is the first RUNS_PER_PART seeds: split it in three
    (whole,) = (path / "parts").iterdir()
    table = pq.read_table(whole)
    whole.unlink()
    checksum = table.schema.metadata[CHECKSUM_KEY]
    edited = table.slice(0, 2).to_pandas()
    edited.loc[0, "outcome"] = "valid"
    edited.loc[1, "error_m"] = 0.5
    edited.to_parquet(path / "parts" / "seeds-000000-000001.parquet")  # no checksum
    kept_checksum = table.slice(2, 2).replace_schema_metadata({CHECKSUM_KEY: checksum})
    kept_checksum = kept_checksum.set_column(4, "error_m", pq.read_table(
        path / "parts" / "seeds-000000-000001.parquet").column("error_m"))  # old checksum
    pq.write_table(kept_checksum, path / "parts" / "seeds-000002-000003.parquet")
    (path / "parts" / "seeds-000004-000005.parquet").write_bytes(b"PAR1 cut short")
    caplog.set_level(logging.WARNING, logger="cptlogs.sim.montecarlo")
    again = run_campaign(path, PARAMS, runs=RUNS, executor=InProcess())
    assert again.seeds_simulated == tuple(range(RUNS))
    pd.testing.assert_frame_equal(again.table, expected)
    pd.testing.assert_frame_equal(pd.read_parquet(path / "runs.parquet"), expected)
    for name, why in (("seeds-000000-000001", "has no checksum"),
                      ("seeds-000002-000003", "fails its checksum"),
                      ("seeds-000004-000005", "cannot be read")):
        assert any(name in r.getMessage() and why in r.getMessage() for r in caplog.records)
    for part in (path / "parts").iterdir():  # the new parts carry a valid checksum
        written = pq.read_table(part)
        assert written.schema.metadata[CHECKSUM_KEY] == records_digest(written).encode()


def test_digest_is_of_the_records():
    table = run_batch(PARAMS, [0], False, None)
    assert records_digest(table) == records_digest(table.replace_schema_metadata({}))
    assert records_digest(table) != records_digest(table.set_column(
        1, "outcome", pa.array(["spurious"])))


def test_a_killed_worker_costs_only_its_runs(tmp_path, expected, monkeypatch, caplog):
    doom(monkeypatch, tmp_path, seed=2, deaths=1)  # the first attempt dies, the next succeeds
    caplog.set_level(logging.WARNING, logger="cptlogs.sim.montecarlo")
    result = run_campaign(tmp_path / "mc", PARAMS, runs=RUNS, executor=LocalExecutor(1))
    pd.testing.assert_frame_equal(result.table, expected)
    assert [p.name for p in tmp_path.glob("death-*")] == ["death-0"]
    died = [r.getMessage() for r in caplog.records if "worker process died" in r.getMessage()]
    assert len(died) == 1 and "4 runs lost; handing them out again" in died[0]


def test_runs_that_keep_killing_workers_are_reported_and_resume(tmp_path, expected,
                                                                monkeypatch):
    doom(monkeypatch, tmp_path, seed=4, deaths=10**6)
    monkeypatch.setattr(montecarlo, "MAX_ATTEMPTS", 1)
    path = tmp_path / "mc"
    # one worker takes the seeds in order: 0-3 finish, 4 kills it, 5 is lost with it
    with pytest.raises(SimError, match=r"^2 runs \(seeds 4, 5\) were lost: worker processes "
                                        r"died 1 times .* the 4 runs that finished are kept "
                                        r".*rerun the same command to resume$"):
        run_campaign(path, PARAMS, runs=RUNS, executor=LocalExecutor(1))
    campaign = open_campaign(path, PARAMS, runs=RUNS)
    assert campaign.missing_seeds() == [4, 5] and not (path / "runs.parquet").exists()
    monkeypatch.undo()
    result = campaign.run(InProcess())
    assert result.seeds_simulated == (4, 5)
    pd.testing.assert_frame_equal(result.table, expected)


@pytest.mark.parametrize("kwargs, match", [
    ({"runs": MAX_RUNS + 1}, rf"runs = {MAX_RUNS + 1} is more than the {MAX_RUNS} runs"),
    ({"seed0": 2**70}, rf"last seed {2**70 + 999} \(seed0 {2**70} \+ runs - 1\) exceeds the "
                        rf"largest seed {MAX_SEED}"),
    ({"seed0": MAX_SEED, "runs": 2}, r"last seed 9223372036854775808 \(seed0"),
])
def test_campaign_size_limits(tmp_path, kwargs, match):
    with pytest.raises(SimError, match=match):
        open_campaign(tmp_path / "mc", PARAMS, **kwargs)
    assert not (tmp_path / "mc").exists()


def test_largest_seed_is_accepted(tmp_path):
    campaign = open_campaign(tmp_path / "mc", PARAMS, runs=1, seed0=MAX_SEED)
    assert campaign.missing_seeds() == [MAX_SEED]


def test_force_deletes_only_what_a_campaign_wrote(tmp_path):
    path = tmp_path / "mc"
    run_campaign(path, replace(PARAMS, t_max_s=5.0), runs=2, keep_missions=True,
                 executor=InProcess())
    mine = {"notes.txt": "mine", "parts/README": "mine too", "missions/plan.txt": "and this"}
    for name, text in mine.items():
        (path / name).write_text(text)
    (path / "summary.png").write_text("a figure")
    campaign = open_campaign(path, PARAMS, runs=1, keep_missions=True, force=True)
    assert campaign.missing_seeds() == [0]
    left = sorted(str(p.relative_to(path)) for p in path.rglob("*"))
    assert left == ["campaign.json", "missions", "missions/plan.txt", "notes.txt", "parts",
                    "parts/README", "summary.png"]
    assert all((path / name).read_text() == text for name, text in mine.items())


@pytest.mark.parametrize("manifest", [None, "{oops", '{"format": "other/1"}'])
def test_force_refuses_a_directory_that_holds_no_campaign(tmp_path, manifest):
    path = tmp_path / "thesis"
    path.mkdir()
    (path / "thesis.tex").write_text("years of work")
    (path / "runs.parquet").write_text("not ours")
    if manifest is not None:
        (path / "campaign.json").write_text(manifest)
    with pytest.raises(SimError, match=r"force replaces only a Monte Carlo campaign"):
        open_campaign(path, PARAMS, runs=1, force=True)
    assert sorted(p.name for p in path.iterdir()) == sorted(
        ["thesis.tex", "runs.parquet", *(["campaign.json"] if manifest else [])])


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture
def dask_cluster(tmp_path):
    """A real ``dask scheduler`` and two single-threaded ``dask worker`` processes (no
    nanny, so killing one kills it for good) on loopback ports; all stopped after."""
    distributed = pytest.importorskip("distributed")
    warm_up(PARAMS)  # the workers load the compiled kernels from numba's cache
    dask = [sys.executable, "-m", "dask"]
    address = f"tcp://127.0.0.1:{free_port()}"
    logs = (tmp_path / "dask.log").open("w")
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port",
                               address.rsplit(":", 1)[1], "--no-dashboard"],
                              stdout=logs, stderr=logs)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen(
                [*dask, "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                 "--no-nanny", "--no-dashboard", "--death-timeout", "30"],
                stdout=logs, stderr=logs))
        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, procs[1:]
    finally:
        for proc in procs:
            proc.kill()
        for proc in procs:
            proc.wait(timeout=30)
        logs.close()


def test_dask_cluster_survives_a_killed_worker(tmp_path, expected, dask_cluster, monkeypatch):
    import cloudpickle

    address, workers = dask_cluster
    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers get die_on
    monkeypatch.setattr(montecarlo, "run_batch",
                        functools.partial(die_on, 3, str(tmp_path), 1))
    (tmp_path / "p.toml").write_text("t_max_s = 10.0\nspinup_s = 10.0\nstart_x_m = 45.0\n"
                                     "start_y_m = -10.0\n")
    out = tmp_path / "mc"
    args = ["sim", "montecarlo", "--runs", str(RUNS), "--params", str(tmp_path / "p.toml"),
            "--scheduler", address, "-o", str(out)]
    thread = ThreadPoolExecutor(1)  # bounded: a hung cluster fails the test, and the
    try:                            # fixture's clean-up then ends the thread
        result = thread.submit(CliRunner().invoke, cli, args).result(timeout=120)
    finally:
        thread.shutdown(wait=False)
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "death-0").exists()
    assert sorted(proc.poll() is None for proc in workers) == [False, True]
    assert [proc.poll() for proc in workers if proc.poll() is not None] == [-signal.SIGKILL]
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), expected)


def test_local_workers_are_capped_per_core(monkeypatch):
    monkeypatch.setattr(montecarlo, "default_workers", lambda: 2)
    for make in (LocalExecutor, lambda n: montecarlo.DaskExecutor(workers=n)):
        with pytest.raises(SimError, match=r"workers = 9 is more than 4 processes per core "
                                            r"\(8 on this machine\)"):
            make(9)
        assert make(8).workers == 8
    assert montecarlo.DaskExecutor("tcp://127.0.0.1:8786", workers=500).workers == 500
