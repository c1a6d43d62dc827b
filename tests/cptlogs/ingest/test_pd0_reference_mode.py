"""The velocity reference of PD0 water velocities: bottom track, GPS (VTG or GGA), none.

The GPS velocities are checked against DOLfYN's own GPS fields (VTG speed and track) and
against positions projected by pyproj (GGA differences), not against the reader's maths.
"""

import functools
import logging
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cptlogs.angles import rotate_clockwise
from cptlogs.cli.main import cli
from cptlogs.dataset.mission import Mission
from cptlogs.errors import IngestError, ProfileError
from cptlogs.geo import LocalFrame
from cptlogs.ingest import ingest
from cptlogs.ingest.adcp import average_cells
from cptlogs.ingest.pd0 import read_ensembles
from cptlogs.ingest.profile import FlowSpec, parse_profile
from tests.dolfynquiet import dolfyn_quiet

pytest.importorskip("mhkit")

ADCP = Path(__file__).parents[2] / "data" / "adcp"  # real files, see its README.md
RIVERPRO = ADCP / "RiverPro_test01.PD0"  # bottom track lost in 3 ensembles, VTG
WINRIVER2 = ADCP / "winriver02.PD0"  # bottom track throughout, GGA for 50 of 75 ensembles
VMDAS = ADCP / "vmdas01_wh.ENX"  # no bottom track, VTG per ensemble
BEAM = ADCP / "RDI_test01.000"  # neither


@functools.cache
def ensembles(path: Path, reference: str = "auto", declination_deg: float = 0.0):
    return read_ensembles(path, FlowSpec(reference=reference, declination_deg=declination_deg))


@functools.cache
def dolfyn_ds(path: Path):
    from mhkit import dolfyn

    with dolfyn_quiet():
        return dolfyn.read(str(path), userdata=False)


def gps_rows(ds) -> np.ndarray:
    """The ensemble index of each of DOLfYN's GPS records (by the ensemble's own time)."""
    index = {t: i for i, t in reversed(list(enumerate(ds["time"].values)))}
    return np.array([index[t] for t in ds["hdwtime_gps"].values])


def flow_of(found, index: np.ndarray) -> np.ndarray:
    """The (2, n) flow rows of the ensembles ``index`` (kept ones)."""
    flow = found.flow.flow
    rows = np.searchsorted(np.flatnonzero(found.flow.kept), index)
    return flow[["east_mps", "north_mps"]].to_numpy()[rows].T


def used_cells(found) -> np.ndarray:
    return found.flow.profile["used"].to_numpy().reshape(len(found.profile.time_ns), -1).T


def test_auto_keeps_the_ensembles_without_bottom_track_by_gps_vtg():
    found = ensembles(RIVERPRO)
    reference = found.flow.reference
    assert (reference == "gps").sum() == 3 and (reference == "bottom-track").sum() == 226
    assert found.drops.no_reference == 0
    # Those three: measured minus the bottom track is missing, so water = measured + VTG,
    # the boat's speed and true track over ground as DOLfYN decodes them.
    ds = dolfyn_ds(RIVERPRO)
    gps = np.flatnonzero(reference == "gps")
    records = {row: k for k, row in enumerate(gps_rows(ds))}
    speed = ds["speed_over_grnd_gps"].values[[records[i] for i in gps]].astype(float)
    track = np.radians(ds["dir_over_grnd_gps"].values[[records[i] for i in gps]].astype(float))
    vel, use = found.profile.vel, used_cells(found)[:, gps]
    measured = np.array([average_cells(vel[c][:, gps], use) for c in (0, 1)])
    expected = measured + np.array([speed * np.sin(track), speed * np.cos(track)])
    np.testing.assert_allclose(flow_of(found, gps), expected, rtol=0, atol=1e-9)
    # Bottom track alone drops them; none keeps them relative to the boat.
    assert ensembles(RIVERPRO, "bottom-track").drops.no_reference == 3
    assert set(ensembles(RIVERPRO, "none").flow.flow["reference"]) == {"none"}


def test_gps_from_gga_differences_over_their_utc_times():
    found = ensembles(WINRIVER2, "gps")
    ds = dolfyn_ds(WINRIVER2)
    rows = gps_rows(ds)
    assert (found.flow.reference == "gps").sum() == 50
    assert found.drops.no_reference == 25  # after 64 s the GGA blocks are empty
    frame = LocalFrame(float(ds["latitude_gps"][0]), float(ds["longitude_gps"][0]))
    x, y = frame.to_xy(ds["latitude_gps"].values, ds["longitude_gps"].values)
    t_s = ds["time_gps"].values.astype("datetime64[ns]").astype("int64") / 1e9
    before, after = np.r_[0, np.arange(len(t_s) - 1)], np.r_[np.arange(1, len(t_s)), len(t_s) - 1]
    span = t_s[after] - t_s[before]
    boat = np.array([(x[after] - x[before]) / span, (y[after] - y[before]) / span])
    assert (span > 0).all() and (span < 30).all()
    np.testing.assert_allclose(found.profile.vel_gps[:, rows], boat, rtol=0, atol=1e-4)
    # Bottom track and GPS agree on the boat's speed (2.3 m/s) within 0.05 m/s.
    note = next(n for n in found.notes if n.startswith("GPS vs bottom track"))
    assert "over 50 ensembles that have both" in note
    bt_speed = np.hypot(*found.profile.vel_bt[:2, rows])
    assert abs(np.hypot(*boat).mean() - bt_speed.mean()) < 0.05


def track(ds, speed_key: str, track_key: str) -> np.ndarray:
    speed = ds[speed_key].values.astype(float)
    radians = np.radians(ds[track_key].values.astype(float))
    return np.array([speed * np.sin(radians), speed * np.cos(radians)])


def test_vmdas_without_vtg_uses_its_own_speed_made_good():
    """VMDAS writes 0 m/s toward 0 deg when it had no VTG; its made-good comes from GGA."""
    ds = dolfyn_ds(VMDAS)
    assert not ds["speed_over_grnd_gps"].values.any()
    found = ensembles(VMDAS)
    assert set(found.flow.flow["reference"]) == {"gps"}
    made_good = track(ds, "speed_made_good_gps", "dir_made_good_gps")
    rows = gps_rows(ds)
    np.testing.assert_allclose(found.profile.vel_gps[:, rows[1:]], made_good[:, 1:], rtol=0,
                               atol=1e-9)
    assert "3713 from differences of GGA positions (VMDAS's speed made good" in " ".join(
        found.notes)


def test_the_gps_velocity_is_turned_into_the_compass_frame_of_the_declination(tmp_path):
    """Ingest turns the flow by +declination; the GPS velocity (true north) must not be."""
    ds = dolfyn_ds(RIVERPRO)
    assert (gps_rows(ds) == np.arange(ds.sizes["time"])).all()  # one record per ensemble
    kept = ensembles(RIVERPRO, "gps").flow.kept[:ds.sizes["time"]]  # DOLfYN's ensembles
    gps = track(ds, "speed_over_grnd_gps", "dir_over_grnd_gps")[:, kept]
    flows = []
    for declination in (0.0, 10.0):
        ingest([RIVERPRO], tmp_path / f"m{declination}", declination_deg=declination,
               reference="gps")
        flows.append(Mission.open(tmp_path / f"m{declination}").flow.iloc[:gps.shape[1]])
    assert set(flows[0]["reference"]) == {"gps"} and len(flows[0]) == gps.shape[1]
    water0 = flows[0][["east_mps", "north_mps"]].to_numpy().T - gps
    water10 = flows[1][["east_mps", "north_mps"]].to_numpy().T - gps
    np.testing.assert_allclose(water10, rotate_clockwise(*water0, 10.0), rtol=0, atol=1e-6)


def test_a_reference_the_file_lacks_is_an_error_naming_the_parameter():
    with pytest.raises(IngestError, match=r"RDI_test01.000: \[flow\] reference = 'gps' but "
                                          r"the file has no GPS velocity") as err:
        ensembles(BEAM, "gps")
    assert err.value.option == "reference"
    assert set(ensembles(BEAM).flow.flow["reference"]) == {"none"}  # auto: neither in the file


def test_the_cli_option_and_its_hint(tmp_path):
    runner = CliRunner()
    ok = runner.invoke(cli, ["ingest", str(RIVERPRO), "--reference", "bottom-track", "-o",
                             str(tmp_path / "m")])
    assert ok.exit_code == 0, ok.output
    assert set(Mission.open(tmp_path / "m").flow["reference"]) == {"bottom-track"}
    bad = runner.invoke(cli, ["ingest", str(BEAM), "--reference", "gps", "-o",
                              str(tmp_path / "n")])
    assert bad.exit_code == 2
    assert "has no GPS velocity; use 'auto' or 'none' (--reference)" in bad.output
    assert not (tmp_path / "n").exists()


def test_the_profile_key_and_its_old_spelling(caplog):
    flow = parse_profile({"flow": {"reference": "gps"}}, "p").flow
    assert flow.reference == "gps"
    with caplog.at_level(logging.WARNING):
        old = parse_profile({"flow": {"bottom_track": "off"}}, "p").flow
    assert old.reference == "none" and "read as reference = 'none'" in caplog.text
    with pytest.raises(ProfileError, match=r"bottom_track = 'on': replaced by reference"):
        parse_profile({"flow": {"bottom_track": "on", "reference": "gps"}}, "p")
    with pytest.raises(ProfileError, match=r"reference = 'gga': expected one of "
                                           r"\['auto', 'bottom-track', 'gps', 'none'\]"):
        parse_profile({"flow": {"reference": "gga"}}, "p")
