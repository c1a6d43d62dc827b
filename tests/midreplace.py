"""A real child process replacing a mission dataset, stopped mid-replace for a test.

The child replaces the mission at ``target`` by one with id "new" through
``Mission.write(force=True)`` and stops, sleeping, right after rename number
``stop`` of the replace: 1 = the target moved to ``.old``, 2 = the new one moved
into place, 0 = before the first rename (journal written and locked), or
:data:`WRITING` = while it writes its temporary copy, before any journal.  The
hooks are its own ``os.rename`` and ``write_manifest``, so the stop is exact and
no test waits on a timer.
"""

import contextlib
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHILD = textwrap.dedent("""
    import os, sys, time
    target, marker, stop = sys.argv[1], sys.argv[2], int(sys.argv[3])
    from cptlogs.dataset import Mission
    real, calls = os.rename, []

    def rename(src, dst):
        if stop == 0:
            open(marker, "w").close()
            time.sleep(600)
        real(src, dst)
        calls.append(dst)
        if len(calls) == stop:
            open(marker, "w").close()
            time.sleep(600)

    def manifest(path):
        open(marker, "w").close()
        time.sleep(600)

    mission = Mission.open(target).with_meta(mission_id="new")
    os.rename = rename
    if stop < 0:
        import cptlogs.files.atomic
        cptlogs.files.atomic.write_manifest = manifest
    mission.write(target, force=True)
""")
WRITING = -1


@contextlib.contextmanager
def replacing(target: Path, stop: int) -> Iterator[subprocess.Popen]:
    """The child, alive and stopped at ``stop``; SIGKILLed (if still running) and reaped
    when the block ends.  The marker file it writes is outside ``target``'s folder."""
    marker = target.parent.parent / f"{target.parent.name}.reached"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(target), str(marker), str(stop)],
                             cwd=ROOT, stderr=subprocess.PIPE)
    try:
        _wait_for(marker, child)
        yield child
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
        child.stderr.close()
        marker.unlink(missing_ok=True)


def _wait_for(marker: Path, child: subprocess.Popen) -> None:
    give_up = time.monotonic() + 120  # a hung child fails the test instead of hanging it
    while not marker.exists():
        if child.poll() is not None:
            raise AssertionError(f"child ended early: {child.stderr.read().decode()}")
        if time.monotonic() > give_up:
            raise AssertionError("child never reached the replace")
        time.sleep(0.02)


def kill_mid_replace(target: Path, stop: int) -> None:
    """Run the child until it reaches ``stop``, then SIGKILL and reap it."""
    with replacing(target, stop):
        pass
