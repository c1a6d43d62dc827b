"""Every real Nortek AD2CP file of the corpus against DOLfYN, the reference decoder.

For each ``.ad2cp`` input (``corpus.of_kind("adcp")``), DOLfYN reads a copy once per
module (``dolfyn.read``; it writes an index beside its input) and rotates each plan
to earth (``dolfyn.rotate2(ds, "earth")``). cptlogs must keep every ensemble
DOLfYN decoded from a record unless a named screen drops it, count every drop by
reason in its notes (kept + drops = DOLfYN's ensembles), give DOLfYN's earth
velocities per ensemble and cell before any reference is subtracted (1e-6 m/s) and
DOLfYN's times rounded to the millisecond (the one correction ``docs/ingest.md``
documents). A file the corpus says cptlogs refuses must have no usable cell in
DOLfYN's own data. Which ensembles DOLfYN made up is read from DOLfYN's own
documented marker (a status word of 0), not from cptlogs.
"""

import shutil
from pathlib import Path

import numpy as np
import pytest
from corpus import Entry, of_kind

from cptlogs.errors import IngestError
from cptlogs.ingest.ad2cp import (
    FILLED,
    MIN_CORRELATION_PCT,
    SUFFIXES,
    Ad2cpReader,
    earth_ensembles,
)
from cptlogs.ingest.profile import Profile, resolve_profile
from tests.dolfynquiet import dolfyn_quiet

dolfyn = pytest.importorskip("mhkit.dolfyn", reason="the AD2CP reference needs the adcp extra")

ENTRIES = [e for e in of_kind("adcp") if e.path.suffix.lower() == ".ad2cp"]
READ = [e for e in ENTRIES if not e.must_refuse]
VEL_TOL_MPS = 1e-6
TIME_TOL_NS = 500_000  # DOLfYN's float seconds rounded to the millisecond


def profile_of(entry: Entry) -> Profile:
    """The profile the corpus ingests ``entry`` with (its ``--profile`` options only)."""
    profile = Profile()
    for name in entry.profiles:
        profile = resolve_profile(name)
    return profile


def dolfyn_plans(path: Path, folder: Path) -> dict:
    """DOLfYN's plans of ``path``, each rotated to earth: {plan: (dataset, earth dataset)},
    read from a copy in ``folder`` (DOLfYN writes an index beside the file it reads)."""
    copy = folder / path.name
    shutil.copyfile(path, copy)
    with dolfyn_quiet():
        raw = dolfyn.read(str(copy), userdata=False)
        datasets = raw if isinstance(raw, tuple) else (raw,)
        return {plan: (ds, dolfyn.rotate2(ds, "earth", inplace=False))
                for plan, suffix in SUFFIXES.items() for ds in datasets
                if f"vel{suffix}" in ds}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """DOLfYN's plans of an entry (:func:`dolfyn_plans`), read once per module."""
    cache: dict[str, dict] = {}

    def read(entry: Entry) -> dict:
        if entry.rel not in cache:
            cache[entry.rel] = dolfyn_plans(entry.path, tmp_path_factory.mktemp("dolfyn"))
        return cache[entry.rel]

    return read


@pytest.fixture(scope="module")
def ours():
    """cptlogs' reading of an entry: (earth_ensembles, the reader's InputData), or the error."""
    cache: dict[str, object] = {}

    def read(entry: Entry):
        if entry.rel not in cache:
            profile = profile_of(entry)
            try:
                cache[entry.rel] = (earth_ensembles(entry.path, profile.flow),
                                    Ad2cpReader().read(entry.path, profile, None))
            except IngestError as err:
                cache[entry.rel] = err
        return cache[entry.rel]

    return read


def recorded(ds, plan: str) -> np.ndarray:
    """DOLfYN's ensembles of ``plan`` that come from a record (it marks made-up ones status 0)."""
    status = f"status{SUFFIXES[plan]}"
    return ds[status].values != 0


def usable_cells(ds, plan: str) -> np.ndarray:
    """(cells, ensembles): finite in every beam and every beam's correlation >= 50 %."""
    suffix = SUFFIXES[plan]
    vel = ds[f"vel{suffix}"].values
    good = np.isfinite(vel).all(axis=0)
    if f"corr{suffix}" in ds:
        good &= (ds[f"corr{suffix}"].values >= MIN_CORRELATION_PCT).all(axis=0)
    return good


def test_the_corpus_has_the_ad2cp_files():
    names = {e.path.name for e in ENTRIES}
    assert {"Sig1000_dp_echo.ad2cp", "Sig_SkippedPings01.ad2cp", "BenchFile01.ad2cp"} <= names
    assert len(ENTRIES) >= 8


@pytest.mark.parametrize("entry", ENTRIES, ids=[e.rel for e in ENTRIES])
def test_refused_only_when_dolfyn_has_no_usable_cell(entry, reference, ours):
    """A refusal is on purpose (corpus ``must_refuse``) and DOLfYN's data agrees with it."""
    got = ours(entry)
    if entry.must_refuse:
        assert isinstance(got, IngestError), f"{entry.rel} was read: {entry.must_refuse}"
        assert "no ensemble gives a usable water velocity" in str(got)
        for plan, (ds, _) in reference(entry).items():
            assert not usable_cells(ds, plan).any(), f"DOLfYN has usable {plan} cells"
    else:
        assert not isinstance(got, IngestError), f"{entry.rel} refused: {got}"


def _read(entry: Entry, reference, ours):
    got = ours(entry)
    assert not isinstance(got, IngestError), f"{entry.rel} refused: {got}"
    ensembles, data = got
    ds, earth = reference(entry)[ensembles.plan]
    return ensembles, data, ds, earth


@pytest.mark.parametrize("entry", READ, ids=[e.rel for e in READ])
def test_every_ensemble_is_kept_or_dropped_for_a_named_reason(entry, reference, ours):
    ensembles, data, ds, _ = _read(entry, reference, ours)
    from_record = recorded(ds, ensembles.plan)
    assert len(ensembles.time_ns) == from_record.sum()
    assert ensembles.dropped[FILLED] == (~from_record).sum()
    assert int(ensembles.kept.sum()) + sum(ensembles.dropped.values()) == len(from_record)
    assert len(data.streams["flow"]) == ensembles.kept.sum()
    note = next(n for n in data.notes if f"{ensembles.plan} ensembles: " in n)
    assert f"{len(from_record)} decoded by DOLfYN = {int(ensembles.kept.sum())} kept" in note
    for reason, count in ensembles.dropped.items():
        assert f"{count} dropped ({reason})" in note


@pytest.mark.parametrize("entry", READ, ids=[e.rel for e in READ])
def test_earth_velocities_are_dolfyns(entry, reference, ours):
    """Every cell of every ensemble from a record, before any reference is subtracted."""
    ensembles, _, ds, earth = _read(entry, reference, ours)
    from_record = recorded(ds, ensembles.plan)
    expected = earth[f"vel{SUFFIXES[ensembles.plan]}"].values[:3][:, :, from_record]
    np.testing.assert_allclose(ensembles.vel, expected.astype(float), rtol=0,
                               atol=VEL_TOL_MPS, equal_nan=True)
    assert np.isfinite(ensembles.vel[:, :, ensembles.kept]).any()


@pytest.mark.parametrize("entry", READ, ids=[e.rel for e in READ])
def test_times_are_dolfyns(entry, reference, ours):
    ensembles, data, ds, _ = _read(entry, reference, ours)
    time = f"time{SUFFIXES[ensembles.plan]}"
    theirs = ds[time].values.astype("datetime64[ns]").astype("int64")[recorded(ds,
                                                                              ensembles.plan)]
    assert np.abs(ensembles.time_ns - theirs).max() <= TIME_TOL_NS
    assert (ensembles.time_ns % 1_000_000 == 0).all()
    np.testing.assert_array_equal(data.streams["flow"]["time_ns"].to_numpy(),
                                  ensembles.time_ns[ensembles.kept])


@pytest.mark.parametrize("entry", READ, ids=[e.rel for e in READ])
def test_flow_profile_holds_every_cell_of_every_plan(entry, reference, ours):
    """Each plan DOLfYN decoded has its recorded ensembles' cells; only the flow plan's are used."""
    ensembles, data, _, _ = _read(entry, reference, ours)
    table = data.flow_profile
    for plan, (ds, _) in reference(entry).items():
        suffix = SUFFIXES[plan]
        cells = ds.sizes[f"range{suffix}"]
        times = ds[f"time{suffix}"].values.astype("datetime64[ns]").astype("int64")
        rows = table[table["time_ns"].isin(ensembles.time_ns if plan == ensembles.plan
                                           else (times[recorded(ds, plan)] + 500_000)
                                           // 1_000_000 * 1_000_000)]
        assert len(rows) == recorded(ds, plan).sum() * cells, plan
        if plan != ensembles.plan:
            assert not rows["used"].any()
