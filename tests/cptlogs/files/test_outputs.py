"""What ``force`` may replace (cptlogs.files.outputs): stamps, manifests, inputs, path edge
cases."""

import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd
import pytest
from matplotlib.figure import Figure

from cptlogs.dataset.mission import MISSION_OUTPUT
from cptlogs.errors import OutputError, OutputExistsError
from cptlogs.evaluation.summary import write_json, write_markdown
from cptlogs.evaluation.table2 import PAPER
from cptlogs.export import write_csv, write_mcap
from cptlogs.files.outputs import MANIFEST, PARQUET, check_output
from cptlogs.ingest import ingest
from cptlogs.replay.sweep import write_sweep
from cptlogs.report.html import write_report
from cptlogs.report.output import save_figure
from tests.conftest import small_mission


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def tiny_figure() -> Figure:
    fig = Figure(figsize=(1, 1))
    fig.add_subplot().plot([0, 1])
    return fig


def test_force_refuses_a_directory_with_a_foreign_file_naming_it(mission, tmp_path):
    out = tmp_path / "user_dir"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    (out / "sub").mkdir()
    with pytest.raises(OutputError, match=r"user_dir is not a mission dataset \(it holds 'sub' "
                                          r"and 1 more\): cptlogs replaces only"):
        mission.write(out, force=True)
    mission.write(tmp_path / "m")
    (tmp_path / "m" / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputError, match=r"holds 'thesis.tex', which cptlogs did not write"):
        mission.write(tmp_path / "m", force=True)
    assert (out / "thesis.tex").read_text() == "years of work" and (out / "sub").is_dir()
    assert (tmp_path / "m" / "thesis.tex").exists()


def test_force_replaces_a_mission_cptlogs_wrote_and_names_every_foreign_count(tmp_path):
    small_mission().write(tmp_path / "m")
    assert (tmp_path / "m" / MANIFEST).is_file()
    again = small_mission(n=120)
    again.write(tmp_path / "m", force=True)
    assert len(pd.read_parquet(tmp_path / "m" / "nav.parquet")) == 120
    for name in ("a.txt", "b.txt"):
        (tmp_path / "m" / name).write_text("x")
    with pytest.raises(OutputError, match=r"holds 'a.txt' and 1 more"):
        again.write(tmp_path / "m", force=True)


def test_a_mission_written_before_manifests_is_replaceable_but_not_with_extras(tmp_path):
    small_mission().write(tmp_path / "m")
    (tmp_path / "m" / MANIFEST).unlink()
    small_mission().write(tmp_path / "m", force=True)
    (tmp_path / "m" / MANIFEST).unlink()
    (tmp_path / "m" / "snapshots.parquet").write_bytes(b"x")
    with pytest.raises(OutputError, match=r"holds 'snapshots.parquet'"):
        small_mission().write(tmp_path / "m", force=True)


def test_a_plain_file_is_never_replaced_by_a_directory_and_vice_versa(mission, tmp_path):
    plain = tmp_path / "notes.txt"
    plain.write_text("mine")
    with pytest.raises(OutputError, match=r"notes.txt is a file, not a directory"):
        mission.write(plain, force=True)
    folder = tmp_path / "figs.png"
    folder.mkdir()
    with pytest.raises(OutputError, match=r"figs.png is a directory, not a file"):
        save_figure(tiny_figure(), folder, dpi=20, force=True)
    assert plain.read_text() == "mine" and folder.is_dir()


def test_an_empty_directory_may_be_replaced_with_force(mission, tmp_path):
    (tmp_path / "m").mkdir()
    with pytest.raises(OutputExistsError, match=r"m already exists: choose another path"):
        mission.write(tmp_path / "m")
    mission.write(tmp_path / "m", force=True)
    assert (tmp_path / "m" / "mission.json").is_file()


WRITERS = {
    "png": lambda p, f: save_figure(tiny_figure(), p, dpi=20, force=f),
    "svg": lambda p, f: save_figure(tiny_figure(), p, force=f),
    "pdf": lambda p, f: save_figure(tiny_figure(), p, force=f),
    "html": lambda p, f: write_report(_report_text(), p, force=f),
    "parquet": lambda p, f: write_sweep(pd.DataFrame({"a": [1.0, 2.0]}), p, force=f),
    "mcap": lambda p, f: write_mcap(small_mission(), p, force=f),
    "md": lambda p, f: write_markdown(PAPER, (), p, force=f),
    "json": lambda p, f: write_json(PAPER, (), p, force=f),
}


def _report_text() -> str:
    from cptlogs.replay.declare import declare
    from cptlogs.report.html import report_html
    m = small_mission()
    return report_html(m, declare(m), dpi=10)


@pytest.mark.parametrize("suffix", sorted(WRITERS))
def test_stamp_round_trip_ours_is_replaced_a_foreign_file_is_not(suffix, tmp_path):
    path = tmp_path / f"out.{suffix}"
    WRITERS[suffix](path, False)
    first = sha(path)
    WRITERS[suffix](path, True)
    assert sha(path) == first  # stamped, yet the same bytes run to run
    foreign = tmp_path / f"foreign.{suffix}"
    foreign.write_bytes(b"the user's own file")
    with pytest.raises(OutputError, match=rf"foreign.{suffix} is not an? .* written by cptlogs"):
        WRITERS[suffix](foreign, True)
    assert foreign.read_bytes() == b"the user's own file"


def test_gif_stamp_round_trip(tmp_path):
    from PIL import Image

    from cptlogs.files.outputs import GIF
    from cptlogs.report.plume import GENERATOR
    frame = Image.new("RGB", (4, 4)).quantize(colors=4)
    path = tmp_path / "a.gif"
    frame.save(path, format="GIF", save_all=True, append_images=[frame], loop=0,
               comment=GENERATOR.encode())
    assert GIF.problem(path) is None
    frame.save(path, format="GIF")
    assert GIF.problem(path) == "is not a GIF animation written by cptlogs"


def test_csv_export_folder_round_trip(tmp_path):
    out = write_csv(small_mission(), tmp_path / "csv")
    write_csv(small_mission(n=120), out, force=True)
    ingest([out], tmp_path / "m")  # the manifest does not disturb ingest
    (out / "notes.md").write_text("x")
    with pytest.raises(OutputError, match=r"holds 'notes.md'"):
        write_csv(small_mission(), out, force=True)
    sensors = tmp_path / "sensors"
    sensors.mkdir()
    (sensors / "nav.csv").write_text("time,x,y\n")
    with pytest.raises(OutputError, match=r"sensors is not a CSV export folder \(it holds "
                                          r"'nav.csv'\)"):
        write_csv(small_mission(), sensors, force=True)


@pytest.mark.parametrize(("given", "inp"), [
    ("mylog.mcap", "mylog.mcap"),   # the raw log itself
    ("sensors", "sensors"),         # the CSV folder read
    ("trip", "trip/log.mcap"),      # a folder holding the input
    ("sensors/m", "sensors"),       # inside an input folder
])
def test_ingest_never_writes_over_or_around_its_input(mission, tmp_path, given, inp):
    (tmp_path / "sensors").mkdir()
    (tmp_path / "trip").mkdir()
    source = write_mcap(mission, tmp_path / inp) if inp.endswith(".mcap") else \
        write_csv(mission, tmp_path / inp, force=True)
    before = {p: sha(p) for p in sorted(tmp_path.rglob("*")) if p.is_file()}
    with pytest.raises(OutputError, match=r"is, holds or lies inside .*: write the output "):
        ingest([source], tmp_path / given, force=True)
    assert {p: sha(p) for p in sorted(tmp_path.rglob("*")) if p.is_file()} == before


def test_inputs_are_compared_through_symbolic_links(mission, tmp_path):
    log = write_mcap(mission, tmp_path / "log.mcap")
    (tmp_path / "alias").symlink_to(tmp_path)
    with pytest.raises(OutputError, match=r"is, holds or lies inside"):
        ingest([tmp_path / "alias" / "log.mcap"], tmp_path / "m" / "..", force=True)
    with pytest.raises(OutputError, match=r"is, holds or lies inside"):
        check_output(tmp_path / "alias" / "log.mcap", PARQUET, True, inputs=[log])


def test_a_symbolic_link_is_never_an_output(mission, tmp_path):
    mission.write(tmp_path / "real")
    (tmp_path / "link").symlink_to(tmp_path / "real")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    for link in ("link", "dangling"):
        with pytest.raises(OutputError, match=rf"{link} is a symbolic link"):
            mission.write(tmp_path / link, force=True)
    assert (tmp_path / "link").is_symlink() and not (tmp_path / "nowhere").exists()


@pytest.mark.parametrize("given", [".", "", ".."])
def test_the_current_directory_is_never_an_output(mission, tmp_path, monkeypatch, given):
    (tmp_path / "d").mkdir()
    monkeypatch.chdir(tmp_path / "d")
    with pytest.raises(OutputError, match=r"is the current directory or one of its parents"):
        mission.write(given, force=True)


def test_a_name_too_long_for_the_temporary_sibling(mission, tmp_path):
    with pytest.raises(OutputError, match=r"the name is 300 bytes long, more than the 200"):
        mission.write(tmp_path / ("x" * 300))


def test_under_a_regular_file(mission, tmp_path):
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(OutputError, match=r"cannot write .*file.txt/m: Not a directory"):
        mission.write(tmp_path / "file.txt" / "m")
    with pytest.raises(OutputError, match=r"cannot write .*file.txt/a/b.png: Not a directory"):
        save_figure(tiny_figure(), tmp_path / "file.txt" / "a" / "b.png")


def test_a_parent_that_cannot_be_created_even_as_root(mission):
    with pytest.raises(OutputError, match=r"cannot write /sys/cptlogs-test/m: "):
        mission.write("/sys/cptlogs-test/m")


NOBODY = 65534
"""The unprivileged user the read-only test runs as when the suite runs as root (CI does)."""
LOAD_CLI = ("import difflib, os, sys; import cptlogs.cli.ingest, cptlogs.ingest; "
            "from cptlogs.cli.main import main; sys.argv[0] = 'cptlogs'; ")
DROP_PRIVILEGES = f"os.setgid({NOBODY}); os.setuid({NOBODY}); "
"""After the imports: the interpreter's own files may be unreadable to that user."""
DUCK = Path(__file__).resolve().parents[3] / "data_samples" / "duck_mission.mcap"


def test_a_read_only_directory():
    """Root writes anywhere, so as root the command runs as an unprivileged user."""
    folder = Path(tempfile.mkdtemp(prefix="cptlogs-ro-"))
    try:
        folder.chmod(0o555)
        code = LOAD_CLI + (DROP_PRIVILEGES if os.geteuid() == 0 else "") + "main()"
        done = subprocess.run([sys.executable, "-c", code, "ingest", str(DUCK), "-o",
                               str(folder / "m")], capture_output=True, text=True, timeout=300)
        assert done.returncode == 2, done.stderr
        assert re.fullmatch(r"cptlogs: error: cannot write .*ro-\w+/m: Permission denied[^\n]*\n",
                            done.stderr)
        assert os.listdir(folder) == []
    finally:
        folder.chmod(0o755)
        shutil.rmtree(folder)


def test_check_output_of_a_directory_where_a_file_is_expected(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "x").write_text("keep")
    with pytest.raises(OutputError, match=r"out is a directory, not a file"):
        check_output(tmp_path / "out", PARQUET, force=True)
    with pytest.raises(OutputExistsError, match=r"out already exists"):
        check_output(tmp_path / "out", MISSION_OUTPUT)
