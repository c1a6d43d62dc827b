"""Run ``cptlogs`` commands in a separate, reused worker process.

The worker imports the CLI once and runs each command through click's
``CliRunner``, so a case costs what the command costs.  A crash of the
worker (a segfault, an abort, running out of memory) or a command that
outlives its time limit becomes an :class:`Outcome` with ``crash`` set
instead of killing the test run; the next command starts a fresh worker.
Everything written to file descriptor 2 during the command (DOLfYN's own
logging, C libraries) is captured along with click's stderr.
"""

import multiprocessing as mp
import os
import tempfile
import traceback
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path

TIMEOUT_S = 120.0
"""A command still running after this long counts as a hang."""


@dataclass(frozen=True)
class Outcome:
    """What one command did: exit code, output, and a traceback or crash if any."""

    args: tuple[str, ...]
    exit_code: int | None
    stdout: str
    stderr: str
    traceback: str | None = None
    crash: str | None = None


def _invoke(args: tuple[str, ...], cwd: str) -> Outcome:
    from click.testing import CliRunner

    from cptlogs.cli.main import cli

    os.chdir(cwd)
    with tempfile.TemporaryFile() as fd2:
        saved = os.dup(2)
        os.dup2(fd2.fileno(), 2)
        try:
            result = CliRunner().invoke(cli, list(args))
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        fd2.seek(0)
        raw = fd2.read().decode("utf-8", "replace")
    tb = None
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        tb = "".join(traceback.format_exception(*result.exc_info))
    return Outcome(args, result.exit_code, result.stdout, result.stderr + raw, tb)


def _serve(conn: Connection) -> None:
    while True:
        request = conn.recv()
        if request is None:
            return
        conn.send(_invoke(*request))


class Worker:
    """One worker process at a time, restarted after a crash or a hang."""

    def __init__(self) -> None:
        self._ctx = mp.get_context("spawn")
        self._process: mp.process.BaseProcess | None = None
        self._conn: Connection | None = None
        self._last_exit: int | None = None

    def _start(self) -> None:
        self._conn, child = self._ctx.Pipe()
        self._process = self._ctx.Process(target=_serve, args=(child,), daemon=True)
        self._process.start()
        child.close()

    def run(self, args: list[str], cwd: Path, timeout_s: float = TIMEOUT_S) -> Outcome:
        """Run ``cptlogs ARGS`` in ``cwd``; a crash or hang is reported, not raised."""
        if self._process is None or not self._process.is_alive():
            self._start()
        args_t = tuple(str(a) for a in args)
        self._conn.send((args_t, str(cwd)))
        try:
            if self._conn.poll(timeout_s):
                return self._conn.recv()
            crash = f"still running after {timeout_s:.0f} s"
        except (EOFError, ConnectionError):
            crash = None
        self.stop()
        if crash is None:
            crash = f"worker died with exit code {self._last_exit}"
        return Outcome(args_t, None, "", "", crash=crash)

    def stop(self) -> None:
        """End the worker process this object started."""
        if self._process is None:
            return
        if self._process.is_alive():
            self._process.kill()
        self._process.join()
        self._last_exit = self._process.exitcode
        self._conn.close()
        self._process = self._conn = None
