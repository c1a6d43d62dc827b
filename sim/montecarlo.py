"""Monte Carlo campaigns: many simulated runs in parallel, resumable, summarised as Table II.

A campaign is ``runs`` consecutive seeds from ``seed0`` simulated with one
:class:`~cptlogs.sim.params.SimParams`; each run is a pure function of ``(params, seed)``
(:func:`cptlogs.sim.run.run`), so the per-run table does not depend on where or in which
order the runs were made.  Runs go in batches of consecutive seeds to an
:class:`Executor`: :class:`LocalExecutor` (processes on this machine) or
:class:`DaskExecutor` (a Dask distributed cluster, the ``cptlogs[dask]`` extra).

The results directory (``docs/montecarlo.md``)::

    campaign.json                   what the campaign is: parameters, their hash, mode
    parts/seeds-AAAAAA-BBBBBB.parquet   finished runs' records (with their SHA-256), as they come
    missions/seed-NNNNNN/           mission datasets (keep_missions, or observe)
    runs.parquet                    the per-run table of the requested seeds, by seed
    summary.md, summary.json        Table II and the fidelity table
                                    (:mod:`cptlogs.evaluation.summary`)

Opening an existing directory with the same parameters and mode resumes it: only
the seeds missing from ``parts/`` are simulated; a part that fails its checksum is
simulated again.  Other parameters are an error unless ``force``, which discards the
old results.  A dead worker costs only the runs it was running: they are retried on
fresh workers (:data:`MAX_ATTEMPTS` times).  Ctrl-C starts no new run, lets the runs
in progress finish and keeps every finished run.
"""

import contextlib
import hashlib
import json
import logging
import multiprocessing
import os
import shutil
import signal
import threading
import time
from collections.abc import Callable, Generator, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from cptlogs.evaluation.fidelity import Row, fidelity_table
from cptlogs.evaluation.paper import GUIDANCE_TURN_RATE_DPS
from cptlogs.evaluation.streamstats import flow_speed_range, heading_rates
from cptlogs.evaluation.summary import write_json, write_markdown
from cptlogs.evaluation.table2 import (
    RUN_COLUMNS,
    VALID_RADIUS_M,
    Table2,
    classify,
    identification_time_s,
    summarize,
)
from cptlogs.files.atomic import atomic_file
from cptlogs.files.textfiles import loads
from cptlogs.imports import optional_module
from cptlogs.sim.errors import SimError
from cptlogs.sim.mission import sample_mask, to_mission
from cptlogs.sim.observe import observe_run
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import MAX_SEED, SimResult, run

MANIFEST = "campaign.json"
PARTS = "parts"
MISSIONS = "missions"
RUNS_FILE = "runs.parquet"
SUMMARY_MD = "summary.md"
SUMMARY_JSON = "summary.json"
OWNED = (MANIFEST, PARTS, MISSIONS, RUNS_FILE, SUMMARY_MD, SUMMARY_JSON)
"""The files and folders of a campaign directory that the campaign writes."""
FORMAT_NAME = "cptlogs-montecarlo/"
FORMAT = f"{FORMAT_NAME}2"
RUNS_PER_PART = 10
"""Finished runs gathered into one part file (fewer written if the campaign stops)."""
MAX_ATTEMPTS = 3
"""Times the runs lost to dead workers are handed out (on fresh workers) before giving up."""
MAX_RUNS = 1_000_000
"""The most runs one campaign may request (the seed list and the table stay in memory)."""
CHECKSUM_KEY = b"cptlogs.sha256"
"""The part file's Parquet key-value metadata entry holding :func:`records_digest`."""
POLL_S = 0.2
"""How often (s) a local executor looks at the stop flag while runs are in progress."""
WORKERS_PER_CORE = 4
"""The most local worker processes per core (each holds a run in memory; more gain nothing)."""

_TYPES = {"seed": pa.int64(), "outcome": pa.string(), "decl_x_m": pa.float64(),
          "decl_y_m": pa.float64(), "error_m": pa.float64(), "decl_t_s": pa.float64(),
          "ident_time_s": pa.float64(), "total_time_s": pa.float64(), "n_hits": pa.int64(),
          "n_lcdps": pa.int64(), "returned": pa.bool_(), "flow_p05_mps": pa.float64(),
          "flow_p95_mps": pa.float64(), "max_heading_rate_dps": pa.float64(),
          "n_heading_intervals": pa.int64(), "n_heading_over_10_dps": pa.int64(),
          "max_water_speed_mps": pa.float64(), "params_hash": pa.string()}
RUN_SCHEMA = pa.schema([(name, _TYPES[name]) for name in RUN_COLUMNS])
"""The Arrow schema of the per-run table (``runs.parquet``)."""

log = logging.getLogger(__name__)


def params_hash(params: SimParams) -> str:
    """16 hex digits of the SHA-256 of the parameters' canonical JSON (sorted keys)."""
    text = json.dumps(params.to_json(), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def run_record(result: SimResult, phash: str) -> dict[str, Any]:
    """One run's row of the per-run table (:data:`cptlogs.evaluation.table2.RUN_COLUMNS`);
    NaN where none.

    ``ident_time_s``: declaration time minus the first time the vehicle came within
    10 m of the source, NaN if it did not before declaring (or never declared).
    The heading rates are those of the nav stream's regular fixes (``nav_rate_hz``),
    the flow-speed percentiles those of the ADCP samples (``flow_rate_hz``) in the
    window of the paper's Fig. 5(a) (:mod:`cptlogs.evaluation.streamstats`).
    """
    p = result.params
    first_s = result.first_time_within_s(VALID_RADIUS_M)
    ident_s = identification_time_s(result.decl_t_s, first_s)
    steps = np.arange(len(result.t_s))
    nav = sample_mask(steps, p.nav_rate_hz, p.dt_s)
    turns = heading_rates(result.t_s[nav], result.heading_deg[nav], GUIDANCE_TURN_RATE_DPS)
    flow = sample_mask(steps, p.flow_rate_hz, p.dt_s)
    flow_low, flow_high = flow_speed_range(result.t_s[flow], result.flow_east_mps[flow],
                                           result.flow_north_mps[flow])
    return {
        "seed": result.seed, "outcome": classify(result.declared, result.error_m),
        "decl_x_m": result.decl_x_m, "decl_y_m": result.decl_y_m, "error_m": result.error_m,
        "decl_t_s": result.decl_t_s, "ident_time_s": ident_s,
        "total_time_s": float(result.t_s[-1]), "n_hits": result.n_hits,
        "n_lcdps": len(result.lcdps), "returned": result.end == "returned",
        "flow_p05_mps": flow_low, "flow_p95_mps": flow_high,
        "max_heading_rate_dps": turns.max_dps, "n_heading_intervals": turns.n_intervals,
        "n_heading_over_10_dps": turns.n_over_limit,
        "max_water_speed_mps": float(np.max(result.speed_mps)), "params_hash": phash,
    }


def records_table(rows: list[dict[str, Any]]) -> pa.Table:
    """Per-run rows as an Arrow table of :data:`RUN_SCHEMA` (NaN becomes null)."""
    frame = pd.DataFrame(rows, columns=list(RUN_COLUMNS))
    return pa.Table.from_pandas(frame, schema=RUN_SCHEMA, preserve_index=False)


def records_digest(table: pa.Table) -> str:
    """SHA-256 (hex) of a part's records: their canonical JSON (rows in order, nulls)."""
    text = json.dumps(table.to_pylist(), separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def mission_name(seed: int) -> str:
    """The directory name of a seed's mission dataset under ``missions/``."""
    return f"seed-{seed:06d}"


def run_batch(params: SimParams, seeds: Sequence[int], observe: bool,
              missions_dir: str | None) -> pa.Table:
    """Simulate ``seeds`` (the task an executor runs); write their missions if asked."""
    phash = params_hash(params)
    rows = []
    for seed in seeds:
        result = run(params, seed, observe=observe)
        if missions_dir is not None:
            path = Path(missions_dir) / mission_name(seed)
            to_mission(result, f"mc-{mission_name(seed)}").write(path, force=True)
        rows.append(run_record(result, phash))
    return records_table(rows)


def warm_up(params: SimParams) -> None:
    """Compile (or load from numba's cache) the simulation kernels with a one-second run."""
    run(replace(params, t_max_s=100 * params.dt_s, spinup_s=0.0), 0)


class Executor(Protocol):
    """Where a campaign's batches run.

    ``workers``: how many run at once (``None``: unknown, e.g. a remote cluster);
    ``shares_local_cache``: the workers use this machine's numba cache, so compiling
    once here first saves each of them the compilation.
    """

    @property
    def workers(self) -> int | None: ...

    @property
    def shares_local_cache(self) -> bool: ...

    def imap_unordered(self, fn: Callable[..., Any], tasks: Sequence[tuple],
                       stop: threading.Event | None = None) -> Generator[Any, None, None]:
        """Yield ``fn(*task)`` for every task as each finishes; closing the iterator cancels.

        Once ``stop`` is set no further task starts (a local executor still yields
        the ones running when they finish).  If a worker dies, the results that did
        finish are yielded, then :class:`WorkerLost` is raised.
        """


class WorkerLost(Exception):
    """A worker died (killed, out of memory): the tasks it was running did not finish.

    An executor raises it after yielding every result that did finish;
    :meth:`Campaign.run` retries the lost runs.  Not a user error: it never
    leaves :mod:`cptlogs.sim.montecarlo`.
    """


def default_workers() -> int:
    """The number of cores this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _check_count(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SimError(f"{name} must be a positive integer, got {value!r}")


def _check_local_workers(workers: int | None) -> None:
    """Refuse more local processes than :data:`WORKERS_PER_CORE` per core."""
    _check_count("workers", workers)
    most = WORKERS_PER_CORE * default_workers()
    if workers is not None and workers > most:
        raise SimError(f"workers = {workers} is more than {WORKERS_PER_CORE} processes per core "
                       f"({most} on this machine): use a Dask cluster to run on more cores")


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@dataclass(frozen=True)
class LocalExecutor:
    """``workers`` spawned processes on this machine.

    Workers ignore Ctrl-C; the campaign's ``stop`` flag cancels the tasks not
    started and the running ones are still yielded when they finish.  Each call of
    :meth:`imap_unordered` starts a fresh pool; a dead worker breaks it
    (:class:`WorkerLost`).
    """

    workers: int | None = None
    shares_local_cache: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if self.workers is None:
            object.__setattr__(self, "workers", default_workers())
        _check_local_workers(self.workers)

    def imap_unordered(self, fn: Callable[..., Any], tasks: Sequence[tuple],
                       stop: threading.Event | None = None) -> Generator[Any, None, None]:
        """See :class:`Executor`."""
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(self.workers, mp_context=context,
                                 initializer=_ignore_sigint) as pool:
            futures = [pool.submit(fn, *task) for task in tasks]
            pending = set(futures)
            broken: BrokenProcessPool | None = None
            try:
                while pending:
                    done, pending = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
                    for future in done:
                        if future.cancelled():
                            continue
                        try:
                            result = future.result()
                        except BrokenProcessPool as err:
                            broken = err
                            continue
                        yield result
                    if stop is not None and stop.is_set():
                        for future in pending:
                            future.cancel()  # refused by those already running
            finally:
                for future in futures:
                    future.cancel()
            if broken is not None:
                raise WorkerLost(f"a worker process died ({broken})") from broken


def _distributed() -> Any:
    return optional_module("distributed", "distributed", "dask", "running on a Dask cluster")


@dataclass(frozen=True)
class DaskExecutor:
    """A Dask distributed cluster: the scheduler at ``address`` (``tcp://host:8786``).

    Without ``address``, a :class:`distributed.LocalCluster` of ``workers``
    single-threaded processes on the loopback interface (default: one per core; its
    HTTP endpoint on a free loopback port), started for the campaign and shut down
    after it.  Remote workers need the
    ``cptlogs`` package and, with ``keep_missions``, the results directory at the
    same path (a shared file system).
    """

    address: str | None = None
    workers: int | None = None
    connect_timeout_s: float = 10.0

    def __post_init__(self) -> None:
        if self.address is None and self.workers is None:
            object.__setattr__(self, "workers", default_workers())
        if self.address is None:
            _check_local_workers(self.workers)
        elif self.workers is not None:
            _check_count("workers", self.workers)

    @property
    def shares_local_cache(self) -> bool:
        """True for a local cluster."""
        return self.address is None

    def imap_unordered(self, fn: Callable[..., Any], tasks: Sequence[tuple],
                       stop: threading.Event | None = None) -> Generator[Any, None, None]:
        """See :class:`Executor`; the scheduler reruns the tasks of a dead worker itself
        (:class:`WorkerLost` once it gives up on one), and on ``stop`` the runs still in
        progress when the next one finishes are abandoned (Dask cannot tell them from
        queued ones)."""
        distributed = _distributed()
        with contextlib.ExitStack() as stack:
            client = stack.enter_context(self._client(distributed, stack))
            futures = [client.submit(fn, *task, pure=False) for task in tasks]
            killed = None
            try:
                for future in distributed.as_completed(futures):
                    try:
                        result = future.result()
                    except distributed.KilledWorker as err:
                        killed = err
                        continue
                    yield result
                    if stop is not None and stop.is_set():
                        break
            finally:
                client.cancel(futures)
            if killed is not None:
                raise WorkerLost(f"the Dask scheduler gave up on a task ({killed})") from killed

    def _client(self, distributed: Any, stack: contextlib.ExitStack) -> Any:
        if self.address is None:
            cluster = stack.enter_context(distributed.LocalCluster(
                n_workers=self.workers, threads_per_worker=1, processes=True,
                host="127.0.0.1", dashboard_address="127.0.0.1:0",
                silence_logs=logging.ERROR))
            return distributed.Client(cluster)
        try:
            return distributed.Client(self.address, timeout=f"{self.connect_timeout_s}s")
        except (OSError, TimeoutError, ValueError) as err:
            raise SimError(f"cannot connect to the Dask scheduler at {self.address}: {err}; "
                           "check the address (tcp://host:8786) and that it is running") \
                from err


@dataclass(frozen=True)
class CampaignResult:
    """What :meth:`Campaign.run` did: the per-run ``table`` (by seed), its Table II
    ``summary`` and ``fidelity`` rows, the seeds simulated by this call and its wall
    time (s)."""

    campaign: "Campaign"
    table: pd.DataFrame
    summary: Table2
    fidelity: tuple[Row, ...]
    seeds_simulated: tuple[int, ...]
    wall_s: float


@dataclass(frozen=True)
class Campaign:
    """An opened results directory ``path`` for ``seeds`` run with ``params``.

    ``observe``: runs never end on a declaration (:func:`cptlogs.sim.run.run`); it implies
    ``keep_missions``, which writes every run's mission dataset.
    """

    path: Path
    params: SimParams
    seeds: range
    observe: bool
    keep_missions: bool

    @property
    def params_hash(self) -> str:
        """:func:`params_hash` of the campaign's parameters."""
        return params_hash(self.params)

    def done_seeds(self) -> set[int]:
        """Seeds whose records are already in ``parts/`` (in parts that pass their checksum)."""
        return set(self._parts()[0].column("seed").to_pylist())

    def damaged_parts(self) -> list[tuple[Path, str]]:
        """The parts that fail their checksum or cannot be read, with the reason."""
        return self._parts()[1]

    def missing_seeds(self) -> list[int]:
        """The requested seeds not simulated yet, in order."""
        done = self.done_seeds()
        return [seed for seed in self.seeds if seed not in done]

    def run(self, executor: Executor | None = None,
            progress: Callable[[int], None] | None = None,
            batch_size: int | None = None) -> CampaignResult:
        """Simulate the missing seeds, then write ``runs.parquet`` and the summaries
        (the fidelity rows of Fig. 6(a) come from the observe run of the first seed).

        ``executor``: default :class:`LocalExecutor` on every core.  Parts that fail
        their checksum are deleted, with a warning, and their runs simulated again.
        ``progress`` is called with the number of runs of each finished task; if it
        (or anything) raises, the remaining tasks are cancelled and every finished
        run is written to ``parts/`` for a resume.  Ctrl-C (SIGINT, when called from
        the main thread) starts no further run, keeps the runs in progress as they
        finish, then raises :class:`KeyboardInterrupt`.  Runs lost to dead workers are
        retried; :class:`SimError` names them if :data:`MAX_ATTEMPTS` did not do.
        ``batch_size``: seeds per task (default 1).
        """
        start = time.perf_counter()
        for path, reason in self.damaged_parts():
            log.warning("campaign part %s %s: deleting it; its runs are simulated again",
                        path, reason)
            path.unlink()
        missing = self.missing_seeds()
        if missing:
            executor = executor if executor is not None else LocalExecutor()
            self._simulate(missing, executor, progress, batch_size or 1)
        table = self.table()
        summary = summarize(table)
        rows = fidelity_table(table, [observe_run(self.params, self.seeds[0])])
        self._write_outputs(table, summary, rows)
        return CampaignResult(self, table, summary, rows, tuple(missing),
                              time.perf_counter() - start)

    def table(self) -> pd.DataFrame:
        """The per-run table of the requested seeds, sorted by seed; raises if any is missing."""
        parts = self._parts()[0]
        wanted = pa.array(list(self.seeds), type=pa.int64())
        rows = parts.filter(pc.is_in(parts.column("seed"), value_set=wanted)).sort_by("seed")
        if rows.num_rows != len(self.seeds):
            raise SimError(f"{self.path}: {len(self.seeds) - rows.num_rows} of the requested "
                           "runs are not simulated yet: run the campaign to complete it")
        return rows.to_pandas()

    def _simulate(self, missing: list[int], executor: Executor,
                  progress: Callable[[int], None] | None, batch_size: int) -> None:
        _check_count("batch_size", batch_size)
        missions = None
        if self.keep_missions:
            (self.path / MISSIONS).mkdir(exist_ok=True)
            missions = str((self.path / MISSIONS).resolve())
        if executor.shares_local_cache:
            warm_up(self.params)
        stop = threading.Event()
        with _PartWriter(self.path / PARTS) as parts, _stop_on_sigint(stop):
            gone = self._attempts(missing, executor, parts, stop, progress, batch_size, missions)
        if stop.is_set():
            raise KeyboardInterrupt
        if gone:
            raise SimError(f"{len(gone)} runs (seeds {_seed_list(gone)}) were lost: worker "
                           f"processes died {MAX_ATTEMPTS} times while running them; the "
                           f"{len(missing) - len(gone)} runs that finished are kept in "
                           f"{self.path}: rerun the same command to resume")

    def _attempts(self, missing: list[int], executor: Executor, parts: "_PartWriter",
                  stop: threading.Event, progress: Callable[[int], None] | None,
                  batch_size: int, missions: str | None) -> list[int]:
        """Hand out the runs not in ``parts`` until none is lost to a dead worker, at most
        :data:`MAX_ATTEMPTS` times; returns the seeds still lost (none if stopped)."""
        for attempt in range(1, MAX_ATTEMPTS + 1):
            todo = [seed for seed in missing if seed not in parts.seeds]
            if not todo or stop.is_set():
                return []
            tasks = [(self.params, batch, self.observe, missions)
                     for batch in _batches(todo, batch_size)]
            log.debug("attempt %d: %d runs in %d tasks", attempt, len(todo), len(tasks))
            try:
                with contextlib.closing(executor.imap_unordered(run_batch, tasks,
                                                                stop)) as results:
                    for records in results:
                        parts.add(records)
                        if progress is not None:
                            progress(records.num_rows)
            except WorkerLost as err:
                log.warning("%s: %d runs lost; %s", err,
                            sum(seed not in parts.seeds for seed in todo),
                            "handing them out again" if attempt < MAX_ATTEMPTS else "giving up")
                continue
            return []
        return [seed for seed in missing if seed not in parts.seeds]

    def _parts(self) -> tuple[pa.Table, list[tuple[Path, str]]]:
        tables, damaged = [], []
        for path in sorted((self.path / PARTS).glob("seeds-*.parquet")):
            table, problem = _read_part(path, self.params_hash)
            if problem is None:
                tables.append(table)
            else:
                damaged.append((path, problem))
        table = pa.concat_tables(tables) if tables else RUN_SCHEMA.empty_table()
        seeds = table.column("seed")
        if len(pc.unique(seeds)) != len(seeds):
            raise SimError(f"{self.path / PARTS}: a seed appears in more than one part; "
                           "rerun with force to start the campaign again")
        return table, damaged

    def _write_outputs(self, table: pd.DataFrame, summary: Table2,
                       rows: tuple[Row, ...]) -> None:
        with atomic_file(self.path / RUNS_FILE, force=True) as tmp:
            pq.write_table(pa.Table.from_pandas(table, schema=RUN_SCHEMA, preserve_index=False),
                           tmp)
        write_markdown(summary, rows, self.path / SUMMARY_MD, force=True)
        write_json(summary, rows, self.path / SUMMARY_JSON, force=True)


class _PartWriter:
    """Finished runs' records, written to ``parts/`` every :data:`RUNS_PER_PART` runs
    and, on leaving the ``with`` block for any reason, whatever is left."""

    def __init__(self, parts_dir: Path) -> None:
        self.parts_dir = parts_dir
        self.seeds: set[int] = set()
        self._pending: list[pa.Table] = []

    def __enter__(self) -> "_PartWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.flush()

    def add(self, records: pa.Table) -> None:
        """Keep ``records``; write a part once :data:`RUNS_PER_PART` runs are waiting."""
        self._pending.append(records)
        self.seeds.update(records.column("seed").to_pylist())
        if sum(t.num_rows for t in self._pending) >= RUNS_PER_PART:
            self.flush()

    def flush(self) -> None:
        """Write the waiting records as one part (sorted by seed) with its checksum."""
        if not self._pending:
            return
        part = pa.concat_tables(self._pending).sort_by("seed")
        seeds = part.column("seed")
        metadata = {**(part.schema.metadata or {}), CHECKSUM_KEY: records_digest(part).encode()}
        path = (self.parts_dir /
                f"seeds-{pc.min(seeds).as_py():06d}-{pc.max(seeds).as_py():06d}.parquet")
        with atomic_file(path) as tmp:
            pq.write_table(part.replace_schema_metadata(metadata), tmp)
        self._pending = []


@contextlib.contextmanager
def _stop_on_sigint(stop: threading.Event) -> Iterator[None]:
    """While inside, a first SIGINT sets ``stop`` (a second raises KeyboardInterrupt)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: object) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _read_part(path: Path, phash: str) -> tuple[pa.Table | None, str | None]:
    """A part's records, or ``None`` and why it is damaged; other parameters raise."""
    try:
        table = pq.read_table(path, schema=RUN_SCHEMA)
        stored = (pq.read_metadata(path).metadata or {}).get(CHECKSUM_KEY)
    except (OSError, pa.ArrowException) as err:
        return None, f"cannot be read ({err})"
    if stored is None:
        return None, "has no checksum"
    if stored.decode("ascii", "replace") != records_digest(table):
        return None, "fails its checksum (its records were changed)"
    hashes = set(table.column("params_hash").to_pylist())
    if hashes - {phash}:
        raise SimError(f"{path} holds runs of other parameters (hash {sorted(hashes)}, "
                       f"campaign {phash}): rerun with force to start again")
    return table, None


def _seed_list(seeds: list[int], shown: int = 5) -> str:
    """``1, 2, 7 and 3 more``: the first ``shown`` seeds of a list."""
    head = ", ".join(str(seed) for seed in seeds[:shown])
    return head if len(seeds) <= shown else f"{head} and {len(seeds) - shown} more"


def _batches(seeds: list[int], size: int) -> list[tuple[int, ...]]:
    """Consecutive seeds in runs of at most ``size`` (a gap starts a new batch)."""
    batches: list[list[int]] = []
    for seed in seeds:
        if batches and len(batches[-1]) < size and batches[-1][-1] == seed - 1:
            batches[-1].append(seed)
        else:
            batches.append([seed])
    return [tuple(batch) for batch in batches]


def manifest(params: SimParams, observe: bool, keep_missions: bool) -> dict[str, Any]:
    """The ``campaign.json`` document: what a results directory holds."""
    return {"format": FORMAT, "params_hash": params_hash(params), "observe": observe,
            "keep_missions": keep_missions, "params": params.to_json()}


def open_campaign(path: Path | str, params: SimParams, runs: int = 1000, seed0: int = 0,
                  observe: bool = False, keep_missions: bool = False,
                  force: bool = False) -> Campaign:
    """Create or reopen the results directory ``path`` for seeds ``seed0 .. seed0 + runs - 1``.

    At most :data:`MAX_RUNS` runs, seeds at most :data:`cptlogs.sim.run.MAX_SEED`.  A
    directory holding a campaign with other parameters or mode raises
    :class:`SimError` unless ``force``, which deletes what the campaign wrote there
    (:data:`OWNED`; other files stay) and starts again.  A non-empty directory that
    holds no campaign is always refused.
    """
    _check_seeds(runs, seed0)
    path = Path(path)
    keep_missions = keep_missions or observe
    wanted = manifest(params, observe, keep_missions)
    if path.exists() and not path.is_dir():
        raise SimError(f"{path} is a file: the results directory must be a directory")
    if path.is_dir() and any(path.iterdir()):
        found, foreign = _read_manifest(path)
        if foreign:
            raise SimError(f"{path} {foreign}: choose another (or an empty) results directory; "
                           "force replaces only a Monte Carlo campaign")
        problem = _mismatch(found, wanted)
        if problem and not force:
            raise SimError(f"{path} {problem}: choose another results directory, or rerun "
                           "with force to discard this campaign's results")
        if problem:
            _clear(path)
    if not (path / MANIFEST).is_file():
        with atomic_file(path / MANIFEST) as tmp:
            tmp.write_text(json.dumps(wanted, indent=2, allow_nan=False) + "\n",
                           encoding="utf-8")
    (path / PARTS).mkdir(exist_ok=True)
    return Campaign(path, params, range(seed0, seed0 + runs), observe, keep_missions)


def _check_seeds(runs: int, seed0: int) -> None:
    for name, value, least in (("runs", runs, 1), ("seed0", seed0, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise SimError(f"{name} must be an integer >= {least}, got {value!r}")
    if runs > MAX_RUNS:
        raise SimError(f"runs = {runs} is more than the {MAX_RUNS} runs one campaign may hold: "
                       "split it into campaigns of other seeds")
    if seed0 + runs - 1 > MAX_SEED:
        raise SimError(f"the last seed {seed0 + runs - 1} (seed0 {seed0} + runs - 1) exceeds "
                       f"the largest seed {MAX_SEED} (2^63 - 1): choose a smaller seed0")


def _read_manifest(path: Path) -> tuple[dict[str, Any], str | None]:
    """``path``'s campaign document, or why the directory does not hold a campaign."""
    try:
        found = loads((path / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}, f"is not empty and holds no Monte Carlo campaign ({MANIFEST})"
    except (OSError, ValueError) as err:
        return {}, f"has an unreadable {MANIFEST} ({err})"
    if not isinstance(found, dict) or not str(found.get("format")).startswith(FORMAT_NAME):
        return {}, f"has a {MANIFEST} that is not a {FORMAT} campaign"
    return found, None


def _mismatch(found: dict[str, Any], wanted: dict[str, Any]) -> str | None:
    if found["format"] != FORMAT:
        return (f"holds a campaign of format {found['format']} (this version writes {FORMAT}, "
                "with other per-run columns)")
    if found.get("params_hash") != wanted["params_hash"] or found.get("params") != \
            wanted["params"]:
        return (f"holds a campaign with other parameters (hash {found.get('params_hash')}, "
                f"these {wanted['params_hash']})")
    for key in ("observe", "keep_missions"):
        if found.get(key) != wanted[key]:
            return f"holds a campaign with {key} = {found.get(key)} (this one: {wanted[key]})"
    return None


def _clear(path: Path) -> None:
    """Delete what a campaign writes in ``path`` (and its unfinished temporary files):
    the files of :data:`OWNED`, the parts in ``parts/``, the missions in ``missions/``;
    those two folders only if nothing else is left in them."""
    for name in (MANIFEST, RUNS_FILE, SUMMARY_MD, SUMMARY_JSON):
        _remove([path / name, *path.glob(f".{name}.*.tmp")])
    for folder, pattern in ((PARTS, "seeds-*.parquet"), (MISSIONS, "seed-*")):
        target = path / folder
        if target.is_symlink():
            target.unlink()
        elif target.is_dir():
            _remove([*target.glob(pattern), *target.glob(f".{pattern}.*.tmp")])
            if not any(target.iterdir()):
                target.rmdir()


def _remove(targets: list[Path]) -> None:
    for target in targets:
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        elif target.exists() or target.is_symlink():
            target.unlink()


def run_campaign(path: Path | str, params: SimParams, runs: int = 1000, seed0: int = 0,
                 executor: Executor | None = None, observe: bool = False,
                 keep_missions: bool = False, force: bool = False,
                 progress: Callable[[int], None] | None = None,
                 batch_size: int | None = None) -> CampaignResult:
    """:func:`open_campaign` then :meth:`Campaign.run`: the whole campaign in one call."""
    campaign = open_campaign(path, params, runs, seed0, observe, keep_missions, force)
    return campaign.run(executor, progress, batch_size)
