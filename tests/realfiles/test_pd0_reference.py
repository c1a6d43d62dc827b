"""The ADCP contract against DOLfYN for every real PD0 file of the corpus (``tests/data``).

For each file, :func:`cptlogs.ingest.pd0.read_ensembles` (what the PD0 reader is built on)
is checked against MHKiT's DOLfYN (``dolfyn.read``, ``dolfyn.rotate2(ds, "earth")``) and
against the file's own bytes, walked here by the PD0 specification:

- every ensemble DOLfYN decodes is kept unless a named screen drops it;
- the drops by reason and the kept ensembles add up to the ensembles in the file;
- per kept ensemble and cell, the earth velocity before the reference is subtracted is
  DOLfYN's within 1e-6 m/s;
- the kept times are DOLfYN's plus the GPS-UTC clock correction (0 without GPS).

Where DOLfYN and the specification disagree, the specification wins: DOLfYN leaves out
the last ensemble of a file that ends exactly on it (it decodes an ensemble only when
another header follows), although that ensemble's checksum passes. The reader keeps it;
its values are checked against DOLfYN's decode of the file followed by an empty 0x7F79
block, which DOLfYN skips.
"""

import re
import struct
from pathlib import Path

import numpy as np
import pytest
from corpus import of_kind

from cptlogs.ingest.pd0 import read_ensembles
from tests.dolfynquiet import dolfyn_quiet

pytest.importorskip("mhkit")

PD0 = [e for e in of_kind("adcp") if e.path.suffix.lower() in (".000", ".pd0", ".enx")]
SCREENS = {"no_good_cell", "no_reference"}
"""The named screens that drop decoded ensembles (``EnsembleDrops``)."""
TOLERANCE_MPS = 1e-6
EMPTY_BLOCK = b"\x7f\x79\x02\x00"


def test_the_corpus_has_the_pd0_files():
    names = {e.path.name for e in PD0}
    assert names >= {"RDI_7f79_2.000", "RDI_test01.000", "RDI_withBT.000",
                     "RiverPro_test01.PD0", "vmdas01_wh.ENX", "winriver01.PD0",
                     "winriver02.PD0"}
    # This module reads every one with the default [flow]; the contract test ingests
    # them the same way (no corpus option).
    assert all(e.options == () and e.must_succeed for e in PD0)


def spec_walk(data: bytes) -> tuple[int, bool, bool]:
    """By the specification: (ensembles whose checksum passes, a cut-short ensemble at the
    end, the file ends exactly on its last ensemble); 0x7F79 blocks skipped by length."""
    pos, intact, last_end = 0, 0, -1
    while pos + 4 <= len(data):
        ident, length = data[pos:pos + 2], struct.unpack_from("<H", data, pos + 2)[0]
        if ident == b"\x7f\x79":
            pos += length + 2
            continue
        assert ident == b"\x7f\x7f", f"byte {pos}: neither 0x7F7F nor 0x7F79"
        if pos + length + 2 > len(data):
            return intact, True, False
        checksum = struct.unpack_from("<H", data, pos + length)[0]
        assert sum(data[pos:pos + length]) & 0xFFFF == checksum, f"byte {pos}: checksum"
        intact, pos = intact + 1, pos + length + 2
        last_end = pos
    cut = pos < len(data) and data[pos:pos + 2] == b"\x7f\x7f"
    return intact, cut, last_end == len(data)


def dolfyn_earth(path: Path):
    """DOLfYN's dataset of ``path`` and its earth-coordinate velocities (3, cells, times)."""
    from mhkit import dolfyn

    with dolfyn_quiet():
        ds = dolfyn.read(str(path), userdata=False)
        earth = dolfyn.rotate2(ds, "earth", inplace=False)
    return ds, earth["vel"].values[:3].astype(float)


@pytest.fixture(scope="module")
def decoded():
    """Per file, decoded once per module: (DOLfYN's dataset, its earth velocities, ours)."""
    cache = {}

    def get(path: Path):
        if path not in cache:
            cache[path] = (*dolfyn_earth(path), read_ensembles(path))
        return cache[path]

    return get


def clock_offset_ns(ds) -> int:
    """GPS UTC minus the ADCP clock, median over DOLfYN's fixes (0 without GPS)."""
    if "time_gps" not in ds or "hdwtime_gps" not in ds:
        return 0
    diff = ds["time_gps"].values.astype("int64") - ds["hdwtime_gps"].values.astype("int64")
    return int(np.median(diff))


ids = [e.rel for e in PD0]


@pytest.mark.parametrize("entry", PD0, ids=ids)
def test_every_decoded_ensemble_is_kept_unless_a_named_screen_drops_it(entry, decoded):
    ds, earth, ours = decoded(entry.path)
    n = ds.sizes["time"]
    screen = ours.flow.screen
    assert set(screen[:n]) <= SCREENS | {""}
    assert int((screen != "").sum()) == ours.drops.no_good_cell + ours.drops.no_reference
    # An ensemble without any valid earth velocity in DOLfYN is dropped for no good cell;
    # every kept one has a used cell where DOLfYN has a finite velocity.
    finite = np.isfinite(earth).all(axis=0) & (np.abs(earth + 32.768) > 1e-4).all(axis=0)
    assert (screen[:n][~finite.any(axis=0)] == "no_good_cell").all()
    used = ours.flow.profile["used"].to_numpy().reshape(len(screen), -1).T[:, :n]
    kept = ours.flow.kept[:n]
    assert (used & finite).any(axis=0)[kept].all()
    assert not used[:, ~kept].any()
    # No reference: neither a bottom-track velocity nor a GPS one for that ensemble.
    no_ref = screen == "no_reference"
    for given in (ours.profile.vel_bt, ours.profile.vel_gps):
        if given is not None:
            assert not np.isfinite(given[:2, no_ref]).all(axis=0).any()


@pytest.mark.parametrize("entry", PD0, ids=ids)
def test_the_drops_by_reason_add_up_to_the_ensembles_in_the_file(entry, decoded):
    ds, _, ours = decoded(entry.path)
    intact, cut, ends_on_last = spec_walk(entry.path.read_bytes())
    kept = int(ours.flow.kept.sum())
    assert kept == len(ours.flow.flow)
    assert kept + ours.drops.total == intact + cut
    assert (ours.drops.damaged, ours.drops.not_decoded, ours.drops.cut_short) == (0, 0, cut)
    # DOLfYN leaves out the last ensemble of a file that ends on it (the module's docstring).
    assert ds.sizes["time"] == intact - ends_on_last
    assert len(ours.profile.time_ns) == intact
    note = next(n for n in ours.notes if n.startswith("ensembles: "))
    numbers = [int(x) for x in re.findall(r"\d+", note)]
    d = ours.drops
    assert numbers == [intact + cut, kept, d.total, d.damaged, d.cut_short, d.not_decoded,
                       d.no_good_cell, d.no_reference]


@pytest.mark.parametrize("entry", PD0, ids=ids)
def test_earth_velocities_are_dolfyns_before_the_reference(entry, decoded):
    ds, earth, ours = decoded(entry.path)
    n = ds.sizes["time"]
    kept = ours.flow.kept[:n]
    assert kept.any()
    np.testing.assert_allclose(ours.profile.vel[:, :, :n][:, :, kept], earth[:, :, kept],
                               rtol=0, atol=TOLERANCE_MPS, equal_nan=True)


def ends_on_last(entry) -> bool:
    return spec_walk(entry.path.read_bytes())[2]


def test_some_files_end_on_their_last_ensemble():
    assert any(ends_on_last(e) for e in PD0) and not all(ends_on_last(e) for e in PD0)


@pytest.mark.parametrize("entry", [e for e in PD0 if ends_on_last(e)], ids=lambda e: e.rel)
def test_the_last_ensemble_dolfyn_leaves_out_is_dolfyns_when_a_block_follows(
        entry, decoded, tmp_path):
    ds, _, ours = decoded(entry.path)
    n = ds.sizes["time"]
    assert len(ours.profile.time_ns) == n + 1
    padded = tmp_path / entry.path.name
    padded.write_bytes(entry.path.read_bytes() + EMPTY_BLOCK)
    ds_all, earth_all = dolfyn_earth(padded)
    assert ds_all.sizes["time"] == n + 1
    np.testing.assert_allclose(ours.profile.vel[:, :, n], earth_all[:, :, n], rtol=0,
                               atol=TOLERANCE_MPS, equal_nan=True)
    last_ns = int(ds_all["time"].values[n].astype("datetime64[ns]").astype("int64"))
    assert abs(int(ours.profile.time_ns[n]) - last_ns - clock_offset_ns(ds)) <= 1_000_000


@pytest.mark.parametrize("entry", PD0, ids=ids)
def test_kept_times_are_dolfyns_after_the_clock_correction(entry, decoded):
    ds, _, ours = decoded(entry.path)
    n = ds.sizes["time"]
    theirs = ds["time"].values.astype("datetime64[ns]").astype("int64") + clock_offset_ns(ds)
    # Within 1 ms: the reader rounds DOLfYN's float seconds to the millisecond.
    assert np.abs(ours.profile.time_ns[:n] - theirs).max() <= 1_000_000
    kept = ours.flow.kept[:n]
    flow_ns = ours.flow.flow["time_ns"].to_numpy()[:int(kept.sum())]
    assert np.abs(flow_ns - theirs[kept]).max() <= 1_000_000
