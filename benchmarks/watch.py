"""``cptlogs watch`` following a mission written in real time: event latency, CPU, memory.

A simulated mission (``--seed``, ``--minutes`` long, traced on after its declaration so
that LCDPs keep coming; chem at 100 Hz, nav at 10 Hz, flow at 1 Hz, as the simulator
samples them) is written as a MOOS alog (``cptlogs sim run --export alog``), or with
``--format mcap`` as an MCAP file being recorded (``--export mcap``, rewritten without
chunks and with its ``cpt`` metadata first, as a recorder that writes each message as
it comes leaves it; it never gets its footer).  A writer thread appends it to the
followed file cycle by cycle, each cycle (the lines or messages of one time stamp) when
the wall clock reaches its log time divided by ``--speed`` (default 1: real time), with
one ``write`` per cycle, and records the wall time at which each cycle reached the
file.  ``cptlogs watch LOG --json --idle S`` runs as a subprocess;
its JSON lines are read as they come, each stamped with its arrival time.

Measured:

- **latency** of every LCDP and declaration event: from the moment the record that
  completed it was on disk to its line's arrival.  An event at ``t_eval`` (an LCDP) or
  ``t_s`` (the declaration) is complete once nav, flow and chem each have a sample at or
  after that time (the chem sample at ``t_eval`` itself, and the samples of the other
  streams that the lag gate waits for): the last of those records to be written is the
  completing one.  p50, p95 and max over the events.
- **CPU** of the watch process (``/proc/PID/stat``: user + system) while the mission is
  written, as a percentage of one core over that wall time.
- **memory**: the watch process's resident set (``VmRSS``) when writing starts, at its
  middle and at its end (flat: the end no larger than the start).

Targets: latency p95 at most 0.5 s; CPU at most 5 % of one core while following in real
time; memory flat over a 4-hour mission (``--minutes 240``).  At ``--speed`` above 1 the
watch has that many times more data to follow per second, so CPU and latency are upper
bounds of the real-time figures.  The watch runs at the script's priority: run it
without ``nice``, on a quiet machine (a loaded one gives the watch less CPU than it asks
for, and its latency grows).  Linux only (``/proc``).

Run: ``.venv/bin/python benchmarks/watch.py [--minutes 10] [--speed 1] [--seed 21]
[--format alog]``
"""

import argparse
import json
import os
import queue
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from resultrow import print_row

ORIGIN = "36.1833,-75.75"
CLI_MAIN = "from cptlogs.cli.main import main; main()"
STREAMS = ("nav", "flow", "chem")
"""The streams an event waits for (the behaviour log is not waited for)."""
IDLE_S = 3.0
"""The watch's ``--idle``: it ends this long after the last cycle is written."""


WATCH_ARGS = {"alog": ["--profile", "moos-nav", "--origin", ORIGIN], "mcap": []}
"""How the watch reads each format (an alog names no origin; the MCAP's metadata does)."""
LABELS = {"alog": "alog", "mcap": "MCAP being recorded (no chunks)"}


@dataclass
class Log:
    """The log to write: its header (an alog's ``%%`` lines; an MCAP's magic and records
    before its first message), its cycles (absolute time ns, bytes) in order, the
    streams of each cycle's lines or messages (bit ``STREAMS.index(stream)`` set for
    each of :data:`STREAMS`), and the mission's ``t0`` (ns)."""

    header: bytes
    cycles: list[tuple[int, bytes]]
    streams: list[int]
    t0_ns: int


def simulated_mission(minutes: float, seed: int):
    """The simulated mission (a :class:`~cptlogs.dataset.Mission`)."""
    from cptlogs.sim.mission import to_mission
    from cptlogs.sim.params import SimParams
    from cptlogs.sim.run import run

    result = run(SimParams(t_max_s=minutes * 60.0), seed, observe=True)
    return to_mission(result, mission_id=f"sim{seed}", origin=ORIGIN)


def simulated_log(minutes: float, seed: int, folder: Path, form: str = "alog") -> Log:
    """The simulated mission as an alog or an MCAP file (written to ``folder``), cut
    into cycles."""
    mission = simulated_mission(minutes, seed)
    if form == "mcap":
        return _mcap_log(mission, folder)
    from cptlogs.export import write_log
    from cptlogs.export.alogwrite import SOURCES

    path = write_log(mission, "alog", folder / "mission.alog")
    bit_of = {source: 1 << STREAMS.index(stream) if stream in STREAMS else 0
              for stream, source in SOURCES.items()}
    lines = path.read_bytes().splitlines(keepends=True)
    body = next(i for i, line in enumerate(lines) if not line.startswith(b"%"))
    start_ns = _logstart_ns(lines[:body])
    cycles: list[tuple[int, bytes]] = []
    streams: list[int] = []
    for line in lines[body:]:
        stamp, _, source = line.split(maxsplit=3)[:3]
        t_ns = start_ns + round(float(stamp) * 1e9)
        if not cycles or cycles[-1][0] != t_ns:
            cycles.append((t_ns, b""))
            streams.append(0)
        cycles[-1] = (t_ns, cycles[-1][1] + line)
        streams[-1] |= bit_of[source.decode()]
    return Log(b"".join(lines[:body]), cycles, streams, mission.meta.t0_ns)


def _mcap_log(mission, folder: Path) -> Log:
    """The mission's MCAP export without chunks, its metadata first, cut into cycles of
    the messages of one log time; the data end and summary left off."""
    import mcap.reader
    import mcap.writer

    from cptlogs.export import write_log
    from cptlogs.ingest.mcapscan import (
        CHANNEL,
        DATA_END,
        MESSAGE,
        MESSAGE_HEAD,
        RECORD_HEAD,
        parse_body,
    )
    from cptlogs.ingest.profile import SPECS

    exported = write_log(mission, "mcap-log", folder / "exported.mcap")
    path = folder / "mission.mcap"
    with open(exported, "rb") as f, open(path, "wb") as out:
        reader = mcap.reader.make_reader(f)
        writer = mcap.writer.Writer(out, use_chunking=False)
        writer.start()
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        messages = list(reader.iter_messages())
        ids: dict[int, int] = {}
        for schema, channel, _ in messages:  # every channel before the first message
            if channel.id not in ids:
                schema_id = writer.register_schema(schema.name, schema.encoding, schema.data)
                ids[channel.id] = writer.register_channel(channel.topic,
                                                          channel.message_encoding, schema_id)
        for _, channel, message in messages:
            writer.add_message(ids[channel.id], message.log_time, message.data,
                               message.publish_time)
        writer.finish()
    bit_of = {SPECS[s].DEFAULT_TOPIC: 1 << STREAMS.index(s) if s in STREAMS else 0
              for s in SPECS}
    data = path.read_bytes()
    pos, topics, header_end = 8, {}, None  # after the magic
    cycles: list[tuple[int, bytes]] = []
    streams: list[int] = []
    while data[pos] != DATA_END:
        opcode, length = RECORD_HEAD.unpack_from(data, pos)
        body, end = pos + RECORD_HEAD.size, pos + RECORD_HEAD.size + length
        if opcode == CHANNEL:
            channel = parse_body(CHANNEL, data[body:end])
            topics[channel.id] = channel.topic
        elif opcode != MESSAGE and header_end is not None:
            raise RuntimeError(f"MCAP record {opcode:#x} among the messages")
        elif opcode == MESSAGE:
            channel_id, _, t_ns, _ = MESSAGE_HEAD.unpack_from(data, body)
            header_end = pos if header_end is None else header_end
            if not cycles or cycles[-1][0] != t_ns:
                cycles.append((t_ns, b""))
                streams.append(0)
            cycles[-1] = (t_ns, cycles[-1][1] + data[pos:end])
            streams[-1] |= bit_of.get(topics[channel_id], 0)
        pos = end
    return Log(data[:header_end], cycles, streams, mission.meta.t0_ns)


def _logstart_ns(header: list[bytes]) -> int:
    line = next(h for h in header if h.startswith(b"%% LOGSTART"))
    whole, _, frac = line.split()[-1].decode().partition(".")
    return int(whole) * 1_000_000_000 + int((frac + "0" * 9)[:9])


def write_in_real_time(log: Log, path: Path, speed: float, written: list[float]) -> None:
    """Append ``log``'s cycles to ``path`` at their log times / ``speed`` from now,
    recording in ``written`` the wall time (``time.monotonic``) each reached the file."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND)
    try:
        start, first_ns = time.monotonic(), log.cycles[0][0]
        for t_ns, data in log.cycles:
            delay = start + (t_ns - first_ns) / 1e9 / speed - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            os.write(fd, data)
            written.append(time.monotonic())
    finally:
        os.close(fd)


def read_lines(stream, into: "queue.Queue[tuple[float, str] | None]") -> None:
    """Every line of ``stream`` with its arrival time, then None."""
    for line in stream:
        into.put((time.monotonic(), line))
    into.put(None)


class Completion:
    """When the record that completed an event at a log time was written: the latest,
    over nav, flow and chem, of the first cycle holding a sample of that stream at or
    after that time."""

    def __init__(self, log: Log, written: list[float]) -> None:
        self.times = np.array([t for t, _ in log.cycles], dtype=np.int64)
        self.written = written
        held = np.array(log.streams, dtype=np.int64)
        self.holding = [np.flatnonzero(held & (1 << k)) for k in range(len(STREAMS))]

    def at(self, t_ns: int) -> float | None:
        """The wall time, or None when a stream has no sample from ``t_ns`` on (the
        event waited for the end)."""
        first = int(np.searchsorted(self.times, t_ns, side="left"))
        walls = []
        for cycles in self.holding:
            j = int(np.searchsorted(cycles, first, side="left"))
            if j == len(cycles):
                return None
            walls.append(self.written[int(cycles[j])])
        return max(walls)


class Process:
    """CPU seconds and resident memory of a process, from ``/proc``."""

    def __init__(self, pid: int) -> None:
        self.pid, self.tick = pid, os.sysconf("SC_CLK_TCK")

    def cpu_s(self) -> float:
        fields = Path(f"/proc/{self.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / self.tick  # utime, stime

    def rss_mb(self) -> float:
        for line in Path(f"/proc/{self.pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
        raise RuntimeError(f"no VmRSS for process {self.pid}")


@dataclass
class Run:
    """What one run measured."""

    latencies_s: list[float]
    cpu_percent: float
    rss_mb: tuple[float, float, float]
    events: int
    wall_s: float


def measure(log: Log, path: Path, speed: float, form: str = "alog") -> Run:
    """Follow ``log`` (a log of format ``form``) written to ``path`` with ``cptlogs
    watch`` and measure it."""
    path.write_bytes(log.header)
    proc = subprocess.Popen([sys.executable, "-c", CLI_MAIN, "watch", str(path),
                             *WATCH_ARGS[form], "--json", "--idle", str(IDLE_S)],
                            stdout=subprocess.PIPE, text=True)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=read_lines, args=(proc.stdout, lines), daemon=True).start()
    try:
        first = lines.get(timeout=600)  # started: it says what it waits for
        if first is None or json.loads(first[1])["event"] != "waiting":
            raise RuntimeError(f"cptlogs watch did not start as expected: {first}")
        watched = Process(proc.pid)
        written: list[float] = []
        writer = threading.Thread(target=write_in_real_time, args=(log, path, speed, written))
        cpu0, wall0, rss = watched.cpu_s(), time.monotonic(), [watched.rss_mb()]
        writer.start()
        while writer.is_alive():
            writer.join(timeout=0.5)
            if len(rss) == 1 and len(written) >= len(log.cycles) // 2:
                rss.append(watched.rss_mb())
        cpu1, wall1 = watched.cpu_s(), time.monotonic()
        rss.append(watched.rss_mb())
        arrivals = []
        while (item := lines.get(timeout=600)) is not None:
            arrivals.append(item)
        proc.wait(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    if proc.returncode != 0:
        raise RuntimeError(f"cptlogs watch exited with status {proc.returncode}")
    latencies = _latencies(log, written, arrivals)
    return Run(latencies, 100 * (cpu1 - cpu0) / (wall1 - wall0),
               (rss[0], rss[1] if len(rss) > 2 else rss[0], rss[-1]), len(latencies),
               wall1 - wall0)


def _latencies(log: Log, written: list[float], arrivals: list[tuple[float, str]]) -> list[float]:
    """The latency of the first report of every LCDP and of the declaration."""
    seen, latencies = set(), []
    completion = Completion(log, written)
    for arrived, line in arrivals:
        event = json.loads(line)
        if event["event"] == "lcdp":
            key, t_s = ("lcdp", event["lcdp"]), event["t_eval_s"]
        elif event["event"] == "declaration":
            key, t_s = ("declaration",), event["t_s"]
        else:
            continue
        if key in seen:
            continue
        seen.add(key)
        done = completion.at(log.t0_ns + round(t_s * 1e9))
        latencies.append(arrived - (written[-1] if done is None else done))
    return latencies


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="mission length")
    parser.add_argument("--speed", type=float, default=1.0, help="times the real pace")
    parser.add_argument("--seed", type=int, default=21, help="the simulated mission's seed")
    parser.add_argument("--format", choices=sorted(WATCH_ARGS), default="alog",
                        help="the log written")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = simulated_log(args.minutes, args.seed, Path(tmp), args.format)
        print(f"mission: {len(log.cycles):,} cycles over {args.minutes:g} min, written at "
              f"{args.speed:g} x real time; load average {os.getloadavg()[0]:.1f}")
        run = measure(log, Path(tmp) / f"live.{args.format}", args.speed, args.format)
    if not run.latencies_s:
        raise RuntimeError("no LCDP and no declaration: choose a longer mission")
    p50 = statistics.median(run.latencies_s)
    p95 = float(np.percentile(run.latencies_s, 95))
    worst = max(run.latencies_s)
    start, middle, end = run.rss_mb
    print(f"latency of {run.events} LCDP and declaration events: min "
          f"{min(run.latencies_s):.2f} s, p50 {p50:.2f} s, p95 {p95:.2f} s, max {worst:.2f} s "
          "(target: p95 <= 0.5 s)")
    print(f"watch CPU: {run.cpu_percent:.1f} % of one core over {run.wall_s:.0f} s "
          "(target: <= 5 % in real time)")
    print(f"watch RSS: {start:.0f} MB at the start, {middle:.0f} MB mid-way, {end:.0f} MB at "
          "the end (target: flat over a 4-hour mission)")
    print_row(f"`watch.py`: `cptlogs watch --json` following a {args.minutes:g}-min simulated "
              f"{LABELS[args.format]} (chem 100 Hz, nav 10 Hz, flow 1 Hz) written at "
              f"{args.speed:g} x real time",
              f"latency p50 {p50:.2f} s, **p95 {p95:.2f} s**, max {worst:.2f} s "
              f"({run.events} events); CPU **{run.cpu_percent:.1f} %** of a core; RSS "
              f"{start:.0f} / {middle:.0f} / {end:.0f} MB (start / middle / end)",
              "p95 <= 0.5 s; CPU <= 5 %; memory flat over 4 h")


if __name__ == "__main__":
    main()
