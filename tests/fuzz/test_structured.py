"""Hypothesis-generated CSV folders, TOML profiles and MCAP ``cpt`` metadata."""

import shutil

import pytest
from fuzzkit import strategies
from fuzzkit.contract import Case, check
from fuzzkit.samples import SCI, stream_times
from fuzzkit.small import write_small_mcap
from hypothesis import example, given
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


HOSTILE_PROFILES = (
    "[chem]\nscale = nan\n", "[chem]\noffset = inf\n", "[nav]\ndeclination_deg = nan\n",
    "[chem]\ntime_offset_s = inf\n", "[chem]\ntime_offset_s = 1e30\n",
    "[nav]\ntime_offset_s = 8e9\n", "[mission]\nthreshold = -1\n",
    "[chem]\nfull_scale = 0\n", "[mission]\nfull_scale = 0.1\nthreshold = 0.2\n",
    "[mission]\norigin_lat = true\n", "[mission]\norigin_lat = 1000\n",
    "[mission]\nmission_id = {a = 1}\n",
)
"""Hostile profiles: no usable rows, overflowing offsets, invalid metadata."""
HOSTILE_METADATA = ({"threshold": "-1"}, {"full_scale": "0"}, {"origin_lat": "1000"},
                  {"threshold": "nan"}, {"full_scale": "inf", "threshold": "0.2"})


WRONG_TYPES = ("[mission]\norigin_lat = true\norigin_lon = -75.0\n",
               "[mission]\nmission_id = {a = 1}\n", "[chem]\nfull_scale = true\n")
"""Profiles whose values have the wrong type: only an error is right."""


@pytest.mark.parametrize("text", WRONG_TYPES)
def test_profile_value_of_wrong_type(text, worker, tmp_path):
    """A boolean or table where a number or text belongs is refused, not converted."""
    log = write_small_mcap(tmp_path / "log.mcap")
    (tmp_path / "profile.toml").write_text(text)
    check(worker, Case("profile wrong types", repr(text),
                       ["ingest", log, "--profile", tmp_path / "profile.toml",
                        "-o", tmp_path / "out"], tmp_path, output=tmp_path / "out",
                       must_refuse="a value has the wrong type"))


def _examples(values, name):
    """Decorate a hypothesis test with an explicit example per value of ``values``."""
    def apply(test):
        for value in values:
            test = example(**{name: value})(test)
        return test
    return apply


HOSTILE_CSV = {
    "unix ms read as s": {"fluorometer.csv": b"time,value\n1700000000000,0.5\n1700000000100,0.6\n"},
    "chem only nan/inf": {"fluorometer.csv": b"time,value\n1700000000,nan\n1700000001,inf\n"},
    "non-utf8 text": {"behavior.csv": b"time,mode\n1700000000,find\xff\n"},
    "non-utf8 header": {"adcp.csv": b"time,ea\xffst,north\n1700000000,1.0,0.0\n"},
    "year 1853": {"adcp.csv": b"time,east,north\n-3654000000,1.0,0.0\n"},
}
"""Hostile CSV folders; every time meant is within a day of Unix 1.7e9 s."""
MEANT_S = 1_700_000_000


@pytest.mark.parametrize("name", sorted(HOSTILE_CSV))
def test_hostile_csv_folder(name, worker, tmp_path):
    """A hostile CSV folder next to an intact nav.csv."""
    folder = tmp_path / "logs"
    folder.mkdir()
    (folder / "nav.csv").write_bytes(b"time,x,y\n1700000000,0.0,0.0\n1700000001,1.0,1.0\n")
    for file, content in HOSTILE_CSV[name].items():
        (folder / file).write_bytes(content)

    def times_as_meant(out):
        wrong = {s: sorted(t)[:2] for s, t in stream_times(out).items()
                 if any(abs(v / 1e9 - MEANT_S) > 86_400 for v in t)}
        assert not wrong, f"times read wrongly (ns): {wrong}"

    check(worker, Case("hostile csv folders", name, ["ingest", folder, "-o", tmp_path / "out"],
                       tmp_path, output=tmp_path / "out", expect=times_as_meant))


@_examples(HOSTILE_PROFILES, "text")
@given(text=strategies.profiles())
def test_profile(text, worker, tmp_path_factory):
    """A generated profile applied to the small MCAP log."""
    work = _fresh(tmp_path_factory)
    log = write_small_mcap(work / "log.mcap", {"origin_lat": "36.0", "origin_lon": "-75.0"})
    (work / "profile.toml").write_text(text)
    check(worker, Case("hypothesis profile", repr(text),
                       ["ingest", log, "--profile", work / "profile.toml", "-o", work / "out"],
                       work, output=work / "out"))


@_examples(HOSTILE_METADATA, "meta")
@given(meta=strategies.metadata())
def test_metadata(meta, worker, tmp_path_factory):
    """The small MCAP log with generated ``cpt`` metadata."""
    work = _fresh(tmp_path_factory)
    log = write_small_mcap(work / "log.mcap", meta)
    check(worker, Case("hypothesis metadata", repr(meta), ["ingest", log, "-o", work / "out"],
                       work, output=work / "out"))
