"""Monte Carlo campaigns: many simulated runs in parallel, resumable, summarised as Table II.

A campaign is ``runs`` consecutive seeds from ``seed0`` simulated with one
:class:`~sim.params.SimParams`; each run is a pure function of ``(params, seed)``
(:func:`sim.run.run`), so the per-run table does not depend on where or in which
order the runs were made.  Runs go in batches of consecutive seeds to an
:class:`Executor`: :class:`LocalExecutor` (processes on this machine) or
:class:`DaskExecutor` (a Dask distributed cluster, the ``cptlogs[dask]`` extra).

The results directory (``docs/montecarlo.md``)::

    campaign.json                   what the campaign is: parameters, their hash, mode
    parts/seeds-AAAAAA-BBBBBB.parquet   one batch's per-run records, written as it finishes
    missions/seed-NNNNNN/           mission datasets (keep_missions, or observe)
    runs.parquet                    the per-run table of the requested seeds, by seed
    summary.md, summary.json        Table II and the fidelity table (:mod:`cptlogs.mcsummary`)

Opening an existing directory with the same parameters and mode resumes it: only
the seeds missing from ``parts/`` are simulated.  Other parameters are an error
unless ``force``, which discards the old results.
"""

import contextlib
import hashlib
import json
import logging
import math
import multiprocessing
import os
import shutil
import signal
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from cptlogs.atomic import atomic_file
from cptlogs.errors import MissingExtraError
from cptlogs.fidelity import Row, fidelity_table
from cptlogs.mcsummary import write_json, write_markdown
from cptlogs.streamstats import GUIDANCE_TURN_RATE_DPS, flow_speed_range, heading_rates
from cptlogs.table2 import RUN_COLUMNS, VALID_RADIUS_M, Table2, classify, summarize
from sim.errors import SimError
from sim.mission import sample_mask, to_mission
from sim.observe import observe_run
from sim.params import SimParams
from sim.run import SimResult, run

MANIFEST = "campaign.json"
PARTS = "parts"
MISSIONS = "missions"
RUNS_FILE = "runs.parquet"
SUMMARY_MD = "summary.md"
SUMMARY_JSON = "summary.json"
OWNED = (MANIFEST, PARTS, MISSIONS, RUNS_FILE, SUMMARY_MD, SUMMARY_JSON)
FORMAT_NAME = "cptlogs-montecarlo/"
FORMAT = f"{FORMAT_NAME}2"
MAX_BATCH = 10
BATCHES_PER_WORKER = 8

_TYPES = {"seed": pa.int64(), "outcome": pa.string(), "decl_x_m": pa.float64(),
          "decl_y_m": pa.float64(), "error_m": pa.float64(), "decl_t_s": pa.float64(),
          "ident_time_s": pa.float64(), "total_time_s": pa.float64(), "n_hits": pa.int64(),
          "n_lcdps": pa.int64(), "returned": pa.bool_(), "flow_p05_mps": pa.float64(),
          "flow_p95_mps": pa.float64(), "max_heading_rate_dps": pa.float64(),
          "n_heading_intervals": pa.int64(), "n_heading_over_10_dps": pa.int64(),
          "max_water_speed_mps": pa.float64(), "params_hash": pa.string()}
RUN_SCHEMA = pa.schema([(name, _TYPES[name]) for name in RUN_COLUMNS])

log = logging.getLogger(__name__)


def params_hash(params: SimParams) -> str:
    """16 hex digits of the SHA-256 of the parameters' canonical JSON (sorted keys)."""
    text = json.dumps(params.to_json(), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def run_record(result: SimResult, phash: str) -> dict[str, Any]:
    """One run's row of the per-run table (:data:`cptlogs.table2.RUN_COLUMNS`); NaN where none.

    ``ident_time_s``: declaration time minus the first time the vehicle came within
    10 m of the source, NaN if it did not before declaring (or never declared).
    The heading rates are those of the nav stream's regular fixes (``nav_rate_hz``),
    the flow-speed percentiles those of the ADCP samples (``flow_rate_hz``) in the
    window of the paper's Fig. 5(a) (:mod:`cptlogs.streamstats`).
    """
    p = result.params
    first_s = result.first_time_within_s(VALID_RADIUS_M)
    ident_s = result.decl_t_s - first_s if first_s <= result.decl_t_s else math.nan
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

    workers: int | None

    @property
    def shares_local_cache(self) -> bool: ...

    def imap_unordered(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> Iterator[Any]:
        """Yield ``fn(*task)`` for every task as each finishes; closing the iterator cancels."""


def default_workers() -> int:
    """The number of cores this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _check_count(name: str, value: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SimError(f"{name} must be a positive integer, got {value!r}")


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@dataclass(frozen=True)
class LocalExecutor:
    """``workers`` spawned processes on this machine.

    Workers ignore Ctrl-C: the parent stops handing out batches, lets the running
    ones finish and stops, so every finished batch is kept.
    """

    workers: int | None = None
    shares_local_cache: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if self.workers is None:
            object.__setattr__(self, "workers", default_workers())
        _check_count("workers", self.workers)

    def imap_unordered(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> Iterator[Any]:
        """See :class:`Executor`."""
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(self.workers, mp_context=context,
                                 initializer=_ignore_sigint) as pool:
            futures = [pool.submit(fn, *task) for task in tasks]
            try:
                for future in as_completed(futures):
                    yield future.result()
            finally:
                for future in futures:
                    future.cancel()


def _distributed() -> Any:
    try:
        import distributed
    except ImportError as err:
        raise MissingExtraError("distributed", "dask", "running on a Dask cluster") from err
    return distributed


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
        if self.workers is not None:
            _check_count("workers", self.workers)

    @property
    def shares_local_cache(self) -> bool:
        """True for a local cluster."""
        return self.address is None

    def imap_unordered(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> Iterator[Any]:
        """See :class:`Executor`."""
        distributed = _distributed()
        with contextlib.ExitStack() as stack:
            client = stack.enter_context(self._client(distributed, stack))
            futures = [client.submit(fn, *task, pure=False) for task in tasks]
            try:
                for future in distributed.as_completed(futures):
                    yield future.result()
            finally:
                client.cancel(futures)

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

    ``observe``: runs never end on a declaration (:func:`sim.run.run`); it implies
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
        """Seeds whose records are already in ``parts/``."""
        return set(self._parts().column("seed").to_pylist())

    def missing_seeds(self) -> list[int]:
        """The requested seeds not simulated yet, in order."""
        done = self.done_seeds()
        return [seed for seed in self.seeds if seed not in done]

    def run(self, executor: Executor | None = None,
            progress: Callable[[int], None] | None = None,
            batch_size: int | None = None) -> CampaignResult:
        """Simulate the missing seeds, then write ``runs.parquet`` and the summaries
        (the fidelity rows of Fig. 6(a) come from the observe run of the first seed).

        ``executor``: default :class:`LocalExecutor` on every core.  ``progress`` is
        called with the number of runs of each batch as its part is written; if it
        (or anything) raises, the remaining batches are cancelled and the parts
        written so far stay for a resume.  ``batch_size``: seeds per task (default:
        about 8 batches per worker, at most :data:`MAX_BATCH`).
        """
        start = time.perf_counter()
        missing = self.missing_seeds()
        if missing:
            executor = executor if executor is not None else LocalExecutor()
            self._simulate(missing, executor, progress, batch_size)
        table = self.table()
        summary = summarize(table)
        rows = fidelity_table(table, observe_run(self.params, self.seeds[0]))
        self._write_outputs(table, summary, rows)
        return CampaignResult(self, table, summary, rows, tuple(missing),
                              time.perf_counter() - start)

    def table(self) -> pd.DataFrame:
        """The per-run table of the requested seeds, sorted by seed; raises if any is missing."""
        parts = self._parts()
        wanted = pa.array(list(self.seeds), type=pa.int64())
        rows = parts.filter(pc.is_in(parts.column("seed"), value_set=wanted)).sort_by("seed")
        if rows.num_rows != len(self.seeds):
            raise SimError(f"{self.path}: {len(self.seeds) - rows.num_rows} of the requested "
                           "runs are not simulated yet: run the campaign to complete it")
        return rows.to_pandas()

    def _simulate(self, missing: list[int], executor: Executor,
                  progress: Callable[[int], None] | None, batch_size: int | None) -> None:
        size = batch_size or _batch_size(len(missing), executor.workers)
        _check_count("batch_size", size)
        missions = None
        if self.keep_missions:
            (self.path / MISSIONS).mkdir(exist_ok=True)
            missions = str((self.path / MISSIONS).resolve())
        if executor.shares_local_cache:
            warm_up(self.params)
        tasks = [(self.params, batch, self.observe, missions)
                 for batch in _batches(missing, size)]
        log.debug("%d runs in %d batches", len(missing), len(tasks))
        with contextlib.closing(executor.imap_unordered(run_batch, tasks)) as results:
            for part in results:
                self._write_part(part)
                if progress is not None:
                    progress(part.num_rows)

    def _write_part(self, part: pa.Table) -> None:
        seeds = part.column("seed").to_pylist()
        path = self.path / PARTS / f"seeds-{seeds[0]:06d}-{seeds[-1]:06d}.parquet"
        with atomic_file(path) as tmp:
            pq.write_table(part, tmp)

    def _parts(self) -> pa.Table:
        tables = [_read_part(path, self.params_hash)
                  for path in sorted((self.path / PARTS).glob("seeds-*.parquet"))]
        table = pa.concat_tables(tables) if tables else RUN_SCHEMA.empty_table()
        seeds = table.column("seed")
        if len(pc.unique(seeds)) != len(seeds):
            raise SimError(f"{self.path / PARTS}: a seed appears in more than one part; "
                           "rerun with --force to start the campaign again")
        return table

    def _write_outputs(self, table: pd.DataFrame, summary: Table2,
                       rows: tuple[Row, ...]) -> None:
        with atomic_file(self.path / RUNS_FILE, force=True) as tmp:
            pq.write_table(pa.Table.from_pandas(table, schema=RUN_SCHEMA, preserve_index=False),
                           tmp)
        write_markdown(summary, rows, self.path / SUMMARY_MD, force=True)
        write_json(summary, rows, self.path / SUMMARY_JSON, force=True)


def _read_part(path: Path, phash: str) -> pa.Table:
    try:
        table = pq.read_table(path, schema=RUN_SCHEMA)
    except (OSError, pa.ArrowException) as err:
        raise SimError(f"cannot read the campaign part {path} ({err}): delete it and rerun "
                       "to simulate its seeds again") from err
    hashes = set(table.column("params_hash").to_pylist())
    if hashes - {phash}:
        raise SimError(f"{path} holds runs of other parameters (hash {sorted(hashes)}, "
                       f"campaign {phash}): rerun with --force to start again")
    return table


def _batch_size(n_runs: int, workers: int | None) -> int:
    if workers is None:
        return MAX_BATCH
    return max(1, min(MAX_BATCH, math.ceil(n_runs / (workers * BATCHES_PER_WORKER))))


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

    A directory holding a campaign with other parameters or mode, or other files
    and no campaign, raises :class:`SimError` unless ``force``, which deletes the
    campaign's own files and folders there (:data:`OWNED`) and starts again.
    """
    for name, value, least in (("runs", runs, 1), ("seed0", seed0, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise SimError(f"{name} must be an integer >= {least}, got {value!r}")
    path = Path(path)
    keep_missions = keep_missions or observe
    wanted = manifest(params, observe, keep_missions)
    if path.exists() and not path.is_dir():
        raise SimError(f"{path} is a file: the results directory must be a directory")
    if path.is_dir() and any(path.iterdir()):
        problem = _mismatch(path, wanted)
        if problem and not force:
            raise SimError(f"{path} {problem}: choose another results directory, or pass "
                           "--force to discard what is there")
        if problem:
            _clear(path)
    if not (path / MANIFEST).is_file():
        with atomic_file(path / MANIFEST) as tmp:
            tmp.write_text(json.dumps(wanted, indent=2, allow_nan=False) + "\n",
                           encoding="utf-8")
    (path / PARTS).mkdir(exist_ok=True)
    return Campaign(path, params, range(seed0, seed0 + runs), observe, keep_missions)


def _mismatch(path: Path, wanted: dict[str, Any]) -> str | None:
    try:
        found = json.loads((path / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return f"is not empty and holds no Monte Carlo campaign ({MANIFEST})"
    except (OSError, json.JSONDecodeError) as err:
        return f"has an unreadable {MANIFEST} ({err})"
    if not isinstance(found, dict) or not str(found.get("format")).startswith(FORMAT_NAME):
        return f"has a {MANIFEST} that is not a {FORMAT} campaign"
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
    for name in OWNED:
        target = path / name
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
