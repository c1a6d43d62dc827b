"""NetCDF export: the IOOS compliance checker's CF-1.10 check finds no error, and xarray
and netCDF4 read back the dataset's own values, times to the nanosecond."""

import json
import math

import netCDF4
import numpy as np
import pandas as pd
import pytest
import xarray as xr
from compliance_checker.runner import CheckSuite

from cptlogs import Mission
from cptlogs.errors import MissingExtraError, OutputError, OutputExistsError
from cptlogs.export import export
from cptlogs.export.netcdf import write_netcdf
from cptlogs.timefmt import series_ns
from tests.conftest import small_mission
from tests.cptlogs.export.kit import ALL


@pytest.fixture(scope="module")
def checker() -> CheckSuite:
    suite = CheckSuite()
    suite.load_all_available_checkers()
    return suite


def cf_errors(checker: CheckSuite, path) -> list[str]:
    """The high-priority failures of the CF-1.10 check, and any check that crashed."""
    dataset = checker.load_dataset(str(path))
    try:
        groups, crashed = checker.run_all(dataset, ["cf:1.10"], skip_checks=[])["cf:1.10"]
    finally:
        dataset.close()  # a second open of the same file would crash HDF5 otherwise
    failed = [f"{r.name}: {r.msgs}" for r in groups if r.weight == 3 and not _passed(r.value)]
    return failed + [f"{name} crashed: {err}" for name, err in crashed.items()]


def _passed(value) -> bool:
    return value if isinstance(value, bool) else value[0] == value[1]


def naive(times: pd.Series) -> np.ndarray:
    return series_ns(times).astype("datetime64[ns]")


@pytest.fixture(scope="module")
def exported(missions, declarations, tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("netcdf")
    return {name: export(missions[name], "netcdf", folder / f"{name}.nc",
                         declaration=declarations[name]) for name in ALL}


@pytest.mark.parametrize("name", ["duck", "sci", "pd0"])
def test_cf_check_has_no_error(checker, exported, name):
    assert cf_errors(checker, exported[name]) == []


def test_the_checker_can_fail(checker, tmp_path):
    broken = write_netcdf(small_mission(), tmp_path / "broken.nc")
    assert cf_errors(checker, broken) == []
    with netCDF4.Dataset(broken, "a") as nc:
        nc["current_speed"].standard_name = "speed_of_the_water"
        nc["lat"].units = "furlongs"
    assert len(cf_errors(checker, broken)) >= 2


@pytest.mark.parametrize("name", ALL)
def test_xarray_reads_back_every_stream(exported, missions, name):
    m = missions[name]
    with xr.open_dataset(exported[name]) as ds:
        assert ds.attrs["Conventions"] == "CF-1.10" and ds.attrs["featureType"] == "trajectory"
        assert ds.attrs["id"] == m.meta.mission_id
        assert (ds["time"].values == naive(m.nav["time"])).all()
        for column, var in (("x_m", "x"), ("y_m", "y"), ("heading_deg", "heading")):
            np.testing.assert_array_equal(ds[var].values, m.nav[column].to_numpy(float))
        if m.meta.origin is not None:
            np.testing.assert_array_equal(ds["lat"].values, m.nav["lat"].to_numpy(float))
            np.testing.assert_array_equal(ds["lon"].values, m.nav["lon"].to_numpy(float))
        else:
            assert "lat" not in ds
        assert (ds["flow_time"].values == naive(m.flow["time"])).all()
        np.testing.assert_array_equal(ds["current_east"].values, m.flow["east_mps"])
        np.testing.assert_array_equal(ds["current_north"].values, m.flow["north_mps"])
        assert (ds["chem_time"].values == naive(m.chem["time"])).all()
        np.testing.assert_array_equal(ds["chem"].values, m.chem["value"])
        assert ds["chem"].attrs["units"] == m.meta.chem.units == "V"
        assert ds["chem"].attrs["hit_threshold"] == m.meta.chem.threshold
        assert list(ds["behavior"].values) == list(m.behavior["mode"])


def test_current_speed_and_direction_follow_the_toward_convention(tmp_path):
    path = write_netcdf(small_mission(), tmp_path / "m.nc")  # current east 1.0, north -0.1
    with xr.open_dataset(path) as ds:
        assert ds["current_speed"].attrs["standard_name"] == "sea_water_speed"
        direction = ds["current_to_direction"]
        assert direction.attrs["standard_name"] == "sea_water_velocity_to_direction"
        assert ds["current_speed"].values == pytest.approx(math.hypot(1.0, 0.1))
        # toward east-south-east: 90 degrees plus atan(0.1), clockwise from north
        assert direction.values == pytest.approx(90.0 + math.degrees(math.atan(0.1)))


@pytest.mark.parametrize("name", ["pd0", "hostile"])
def test_flow_profile_is_a_time_by_cell_grid(exported, missions, name):
    profile = missions[name].flow_profile
    with xr.open_dataset(exported[name]) as ds:
        assert ds["profile_east"].dims == ("profile_time", "cell")
        rows = np.searchsorted(ds["profile_time"].values, naive(profile["time"]))
        cols = profile["cell"].to_numpy() - 1
        for column in ("range_m", "east_mps", "north_mps", "up_mps"):
            var = ds["profile_" + column.split("_")[0]].values
            np.testing.assert_array_equal(var[rows, cols], profile[column].to_numpy(float))
        for column in ("good", "used"):
            np.testing.assert_array_equal(ds[f"profile_{column}"].values[rows, cols],
                                          profile[column].to_numpy(float))
        assert int(np.isnan(ds["profile_east"].values).sum()) >= (name == "hostile") * 2


def test_netcdf4_reads_exact_nanoseconds_and_the_metadata(exported, missions):
    m = missions["pd0"]
    with netCDF4.Dataset(exported["pd0"]) as nc:
        nc.set_auto_mask(False)
        assert nc["time"].units == "nanoseconds since 1970-01-01"
        assert nc["time"].dtype == np.int64
        np.testing.assert_array_equal(nc["time"][:], series_ns(m.nav["time"]))
        np.testing.assert_array_equal(nc["flow_time"][:], series_ns(m.flow["time"]))
        assert nc.mission_id == m.meta.mission_id
        assert nc.mission_origin_lat == m.meta.origin.lat
        assert nc.mission_chem_threshold == m.meta.chem.threshold
        provenance = json.loads(nc.mission_provenance)
        assert [p["format"] for p in provenance] == ["mcap", "pd0"]
        assert "pd0 " in nc.source and "winriver01.PD0" in nc.source


def test_lcdps_and_the_declaration(exported, missions, declarations):
    m, d = missions["duck"], declarations["duck"]
    with xr.open_dataset(exported["duck"], group="lcdps") as ds:
        assert list(ds["lcdp"].values) == list(range(1, d.n_lcdps + 1))
        for column in ("x_m", "y_m", "lat", "lon", "value", "r_m"):
            np.testing.assert_array_equal(ds[f"lcdp_{column}"].values, d.lcdps[column])
        t_last = m.meta.t0_ns + np.round(d.lcdps["t_last_s"] * 1e9).astype(np.int64)
        assert (ds["lcdp_t_last"].values == t_last.to_numpy().astype("datetime64[ns]")).all()
        # no float residue: a chem sample's time, a whole number of 10 ms
        assert str(ds["lcdp_t_last"].values[0]).endswith("0000000")
        declaration = ds["declaration"]
        assert int(declaration.values) == 1 and d.declared
        assert declaration.attrs["lat"] == d.lat and declaration.attrs["time_utc"] == d.time_utc
        assert declaration.attrs["param_eps_m"] == 4.0


@pytest.mark.parametrize("streams", [("chem",), ("nav",), ("flow", "behavior")])
def test_missions_lacking_streams(tmp_path, checker, streams):
    full = small_mission()
    m = Mission.build("part", **{s: full.table(s) for s in streams}, origin=full.meta.origin)
    path = write_netcdf(m, tmp_path / "m.nc")
    assert cf_errors(checker, path) == []
    with xr.open_dataset(path) as ds:
        assert ("time" in ds.dims) == ("nav" in streams)
        assert ("chem" in ds) == ("chem" in streams)


def test_force_replaces_only_a_netcdf_cptlogs_wrote(tmp_path):
    path = write_netcdf(small_mission(), tmp_path / "m.nc")
    with pytest.raises(OutputExistsError, match=r"m.nc already exists"):
        write_netcdf(small_mission(), path)
    write_netcdf(small_mission(), path, force=True)
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", [1.0])}).to_netcdf(foreign)
    with pytest.raises(OutputError, match=r"foreign.nc is not a NetCDF file written by cptlogs"):
        write_netcdf(small_mission(), foreign, force=True)
    notes = tmp_path / "notes.nc"
    notes.write_text("my notes")
    with pytest.raises(OutputError, match=r"notes.nc is not a NetCDF file written by cptlogs"):
        write_netcdf(small_mission(), notes, force=True)
    assert notes.read_text() == "my notes"


def test_a_missing_extra_names_it(tmp_path, monkeypatch):
    import cptlogs.imports

    real = cptlogs.imports.importlib.import_module

    def no_xarray(name, *args):
        if name.startswith("xarray"):
            raise ImportError(name)
        return real(name, *args)

    monkeypatch.setattr(cptlogs.imports.importlib, "import_module", no_xarray)
    with pytest.raises(MissingExtraError, match=r"the NetCDF export needs the optional package "
                                                r"'xarray'.*cptlogs\[export\]"):
        write_netcdf(small_mission(), tmp_path / "m.nc")
    assert not (tmp_path / "m.nc").exists()


def test_lcdp_times_are_exact_and_box_members_numbered_from_one(missions, declarations, tmp_path):
    duck, result = missions["duck"], declarations["duck"]
    with netCDF4.Dataset(write_netcdf(duck, tmp_path / "d.nc", result)) as nc:
        group = nc.groups["lcdps"]
        group.set_auto_mask(False)
        t_eval = group.variables["lcdp_t_eval"][:]
        members = group.variables["lcdp_box_members"][:]
    table = result.lcdps
    np.testing.assert_array_equal(t_eval, duck.meta.t0_ns + table["t_eval_ns"].to_numpy())
    for row, expected in zip(members, table["box_members"], strict=True):
        assert [m - 1 for m in row if m != -1] == list(expected)
