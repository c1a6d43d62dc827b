"""Hypothesis-generated CSV folders, TOML profiles and MCAP ``cpt`` metadata."""

import shutil

from fuzzkit import strategies
from fuzzkit.contract import Case, check
from fuzzkit.samples import SCI
from fuzzkit.small import write_small_mcap
from hypothesis import given
from hypothesis import strategies as st


def _fresh(tmp_path_factory):
    return tmp_path_factory.mktemp("case")


@given(data=st.data())
def test_csv_folder(data, worker, tmp_path_factory):
    """A folder of generated CSV files (and sometimes the sample's mission.toml)."""
    work = _fresh(tmp_path_factory)
    folder = work / "logs"
    folder.mkdir()
    names = data.draw(st.lists(st.sampled_from(sorted(strategies.FIELDS)), min_size=1,
                               unique=True), label="files")
    for name in names:
        (folder / name).write_bytes(data.draw(strategies.csv_files(name), label=name))
    if data.draw(st.booleans(), label="mission.toml"):
        shutil.copy(SCI / "mission.toml", folder)
    check(worker, Case("hypothesis csv", repr(sorted(names)),
                       ["ingest", folder, "-o", work / "out"], work, output=work / "out"))


@given(text=strategies.profiles())
def test_profile(text, worker, tmp_path_factory):
    """A generated profile applied to the small MCAP log."""
    work = _fresh(tmp_path_factory)
    log = write_small_mcap(work / "log.mcap", {"origin_lat": "36.0", "origin_lon": "-75.0"})
    (work / "profile.toml").write_text(text)
    check(worker, Case("hypothesis profile", repr(text),
                       ["ingest", log, "--profile", work / "profile.toml", "-o", work / "out"],
                       work, output=work / "out"))


@given(meta=strategies.metadata())
def test_metadata(meta, worker, tmp_path_factory):
    """The small MCAP log with generated ``cpt`` metadata."""
    work = _fresh(tmp_path_factory)
    log = write_small_mcap(work / "log.mcap", meta)
    check(worker, Case("hypothesis metadata", repr(meta), ["ingest", log, "-o", work / "out"],
                       work, output=work / "out"))
