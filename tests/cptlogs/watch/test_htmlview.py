"""The report ``watch --html`` rewrites: at the right readings of the watch's clock and not
between, atomically (nothing left beside it), at the end exactly what ``cptlogs report``
writes of the dataset the watch wrote, and an existing file refused as ``report -o``
refuses it."""

import os
import re
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.errors import OutputError, OutputExistsError, WatchError
from cptlogs.files.outputs import HTML_META
from cptlogs.ingest import ingest
from cptlogs.replay.methods import get_method
from cptlogs.watch.htmlview import HtmlView
from cptlogs.watch.live import IngestOptions, LiveInputs
from cptlogs.watch.replay import live_replay
from cptlogs.watch.session import Watch
from tests.cptlogs.report.conftest import build
from tests.cptlogs.watch.test_session import DUCK, SCI, FakeClock

TITLE = re.compile(r"<title>cptlogs report: (\S+)</title>")


def shown(path: Path) -> str | None:
    """The mission id in the title of the report at ``path`` (``None``: no file)."""
    if not path.exists():
        return None
    return TITLE.search(path.read_text(encoding="utf-8"))[1]


def test_the_report_is_rewritten_every_s_of_the_watch_clock_and_at_the_end(tmp_path):
    """Snapshots at 1, 5, 11 and 20.5 s of the watch's clock, the finished files at 21 s,
    every 10 s: written at 1 s (the first), 11 s (10 s after), not at 5 s nor at 20.5 s
    (9.5 s after 11 s), and at the end; each snapshot's mission has its own id."""
    method = get_method("siz_m")
    path = tmp_path / "live.html"
    view = HtmlView(path, every_s=10.0, dpi=30)
    assert not path.exists()  # nothing is written before the first snapshot
    seen = []
    for i, now in enumerate([1.0, 5.0, 11.0, 20.5, None]):
        mission = build(mission_id=f"m{i}")
        horizon = None if now is None else mission.meta.t0_ns + 30 * 10**9
        view.update(live_replay(mission, method, method.defaults(), horizon), horizon,
                    21.0 if now is None else now)
        seen.append(shown(path))
        assert os.listdir(tmp_path) == ["live.html"]  # no temporary file beside it
    view.close()
    assert seen == ["m0", "m0", "m2", "m2", "m4"]


@pytest.mark.parametrize("every_s", [0.0, -1.0, float("nan"), float("inf")])
def test_every_must_be_a_finite_number_of_seconds_above_zero(tmp_path, every_s):
    with pytest.raises(WatchError, match="every_s must be a finite number of seconds above 0"):
        HtmlView(tmp_path / "live.html", every_s=every_s)


def test_at_the_end_the_report_is_cptlogs_report_of_the_dataset_watched(tmp_path):
    """The finished files' report (the snapshots' are those of the same functions, above)."""
    live = tmp_path / "live" / DUCK.name
    live.parent.mkdir()
    shutil.copy(DUCK, live)
    view = HtmlView(tmp_path / "live.html")
    with Watch([live], lambda event: None, output=tmp_path / "m", sinks=[view],
               clock=FakeClock()) as watch:
        watch.finish("test")
    reported = CliRunner().invoke(cli, ["report", str(tmp_path / "m"), "-o",
                                        str(tmp_path / "report.html")])
    assert reported.exit_code == 0, reported.output
    assert (tmp_path / "live.html").read_bytes() == (tmp_path / "report.html").read_bytes()
    assert sorted(os.listdir(tmp_path)) == ["live", "live.html", "m", "report.html"]


def test_an_existing_file_is_replaced_only_with_force_and_only_if_cptlogs_wrote_it(tmp_path):
    theirs, ours = tmp_path / "notes.html", tmp_path / "ours.html"
    theirs.write_text("<html>my notes</html>")
    ours.write_text(f"<html><head>{HTML_META}</head></html>")
    for path in (theirs, ours):
        with pytest.raises(OutputExistsError, match="already exists"):
            HtmlView(path)
    with pytest.raises(OutputError, match="is not an HTML report written by cptlogs"):
        HtmlView(theirs, force=True)
    assert HtmlView(ours, force=True).path == ours
    assert theirs.read_text() == "<html>my notes</html>"


def test_watch_refuses_an_html_file_as_report_o_refuses_it(tmp_path):
    theirs = tmp_path / "notes.html"
    theirs.write_text("<html>my notes</html>")
    runner = CliRunner()
    for force in ([], ["--force"]):
        reported = runner.invoke(cli, ["report", str(tmp_path / "m"), "-o", str(theirs),
                                       *force])
        watched = runner.invoke(cli, ["watch", str(DUCK), "--html", str(theirs), *force])
        assert reported.exit_code == watched.exit_code == 2
        assert watched.stderr == reported.stderr and watched.stdout == ""
        assert watched.stderr.startswith("cptlogs: error: ")
    assert theirs.read_text() == "<html>my notes</html>"


@pytest.mark.parametrize("args, message", [
    (["--html", "{tmp}/m/live.html", "-o", "{tmp}/m"], "is, holds or lies inside"),
    (["--html", "{log}"], "is, holds or lies inside"),
    (["--html", "{tmp}/live.html", "--every", "0"], "(--every)"),
    (["--every", "5"], "give --html"),
])
def test_bad_html_options_are_refused_before_watching(tmp_path, args, message):
    log = shutil.copy(DUCK, tmp_path / "duck.mcap")
    args = [a.format(tmp=tmp_path, log=log) for a in args]
    result = CliRunner().invoke(cli, ["watch", str(log), *args])
    assert result.exit_code == 2 and message in result.stderr, result.output
    assert result.stdout == "" and sorted(os.listdir(tmp_path)) == ["duck.mcap"]


def test_a_snapshot_names_the_real_inputs_as_ingest_does(tmp_path):
    """What a snapshot's report shows of the inputs (provenance, the ingest record) is
    what ``ingest`` records of the real files, not of the watch's private copies."""
    live = tmp_path / "live"
    shutil.copy(DUCK, tmp_path / "duck.mcap")
    shutil.copytree(SCI, live)
    for inputs in ([tmp_path / "duck.mcap"], [live]):
        with LiveInputs(inputs, IngestOptions()) as followed:
            followed.poll()
            snapshot = followed.snapshot().result.mission.meta
        ingested = ingest(inputs, None).mission.meta
        assert snapshot.provenance == ingested.provenance
        assert snapshot.ingest == ingested.ingest
