"""The PD0 reader's own decoding (``cptlogs.ingest.pd0decode``) against DOLfYN's.

For every real PD0 file of the corpus that the decoder takes, each array it gives is
DOLfYN's exactly (same values, same dtype, NaN where DOLfYN has NaN): the ADCP clock,
the cell ranges, the velocities, the bottom track, the beam angle and cell size, and
the GPS records (their times, positions, VTG and made-good velocities, in DOLfYN's
order and choice); the quality mask is :func:`good_cells` of DOLfYN's velocities and
percent good.  DOLfYN reads the intact ensembles followed by an empty 0x7F79 block, as
the reader gives them to it.  The files it does not take are named, each with why, and
no ensemble of them is one it takes alone (so no part of them is decoded by it either).
And a part of a file decodes to the whole file's values for its ensembles.
"""

from pathlib import Path

import numpy as np
import pytest
from corpus import of_kind

from cptlogs.ingest.pd0 import END_BLOCK
from cptlogs.ingest.pd0decode import decode, good_cells, takes_none
from cptlogs.ingest.pd0scan import Pd0Layout, intact_bytes, read_layout
from tests.dolfynquiet import dolfyn_quiet

pytest.importorskip("mhkit")

PD0 = {e.path.name: e.path for e in of_kind("adcp")
       if e.path.suffix.lower() in (".000", ".pd0", ".enx")}
TAKEN = ("RDI_7f79_2.000", "RDI_withBT.000", "vmdas01_wh.ENX")
NOT_TAKEN = {
    "RDI_test01.000": "beam coordinates",
    "RiverPro_test01.PD0": "beam coordinates, a RiverPro (firmware 56), cell counts vary",
    "winriver01.PD0": "ship coordinates, WinRiver's NMEA blocks",
    "winriver02.PD0": "ship coordinates, WinRiver II's NMEA blocks",
}
GPS_FIELDS = (("time", "time_gps"), ("adcp_time", "hdwtime_gps"), ("lat", "latitude_gps"),
              ("lon", "longitude_gps"), ("speed_over_ground_mps", "speed_over_grnd_gps"),
              ("track_deg", "dir_over_grnd_gps"), ("speed_made_good_mps", "speed_made_good_gps"),
              ("direction_made_good_deg", "dir_made_good_gps"))


def test_the_corpus_has_every_file_named_here():
    assert set(PD0) == set(TAKEN) | set(NOT_TAKEN)


def dolfyn_of(data: np.ndarray, found: Pd0Layout, tmp_path: Path):
    from mhkit import dolfyn

    copy = tmp_path / "intact.pd0"
    copy.write_bytes(intact_bytes(data, found) + END_BLOCK)
    with dolfyn_quiet():
        return dolfyn.read(str(copy), userdata=False)


def assert_same(ours: np.ndarray, theirs: np.ndarray, name: str) -> None:
    assert ours.dtype == theirs.dtype, name
    assert ours.shape == theirs.shape, name
    if ours.dtype.kind == "M":
        assert np.array_equal(ours.view("int64"), theirs.view("int64")), name
    else:
        assert np.array_equal(ours, theirs, equal_nan=True), name


@pytest.mark.parametrize("name", TAKEN)
def test_each_array_is_dolfyns(name, tmp_path):
    data, found = read_layout(PD0[name])
    ours = decode(data, found)
    assert ours is not None
    ds = dolfyn_of(data, found, tmp_path)
    assert ds.attrs["coord_sys"] == "earth"
    assert_same(ours.time, ds["time"].values, "time")
    assert_same(ours.range_m, ds["range"].values, "range")
    assert_same(ours.vel, ds["vel"].values, "vel")
    assert np.array_equal(ours.good, good_cells(ds["vel"].values, ds["prcnt_gd"].values, "earth"))
    assert (ours.beam_angle_deg, ours.cell_size_m) == (ds.attrs["beam_angle"],
                                                      ds.attrs["cell_size"])
    assert (ours.vel_bt is None) == ("vel_bt" not in ds)
    if ours.vel_bt is not None:
        bt = ds["vel_bt"].where(np.abs(ds["vel_bt"] + 32.768) > 1e-4).values
        assert_same(ours.vel_bt, bt, "vel_bt")
        assert_same(ours.dist_bt, ds["dist_bt"].values, "dist_bt")
        assert np.isfinite(ours.vel_bt).any()
    assert (ours.gps is None) == ("time_gps" not in ds)
    if ours.gps is not None:
        for field, key in GPS_FIELDS:
            assert_same(getattr(ours.gps, field), ds[key].values, key)
        assert ours.gps.fix is None and "fix_gps" not in ds


@pytest.mark.parametrize("name", sorted(NOT_TAKEN))
def test_the_files_it_does_not_take(name):
    data, found = read_layout(PD0[name])
    assert decode(data, found) is None
    assert takes_none(data, found)


@pytest.mark.parametrize("name", TAKEN)
def test_a_part_decodes_to_the_wholes_values(name):
    data, found = read_layout(PD0[name])
    whole = decode(data, found)
    assert not takes_none(data, found)
    n = len(found.ensembles)
    for first, last in ((0, 2), (n // 3, n // 3 + 1), (max(0, n - 5), n)):
        part = decode(data, Pd0Layout(found.size, found.ensembles[first:last],
                                      found.damaged, 0, None))
        assert part is not None
        assert np.array_equal(part.time, whole.time[first:last])
        assert np.array_equal(part.vel, whole.vel[..., first:last], equal_nan=True)
        assert np.array_equal(part.good, whole.good[:, first:last])
        if whole.gps is not None:  # one record per ensemble in vmdas01: same rows
            assert np.array_equal(part.gps.lat, whole.gps.lat[first:last])
