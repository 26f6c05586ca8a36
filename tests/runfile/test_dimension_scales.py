"""HDF5 dimension scales: xarray (h5netcdf) opens /processed on a `time_s` axis and the PSD and coherence on a
`frequency_hz` axis, with units, instead of phony_dim_*; drillrig's own readers still see only the signals."""
import shutil

import h5py
import numpy as np
import pytest
import xarray as xr

from drillrig.processing import process_run
from drillrig.runfile import Spectrum, open_run
from drillrig.simulation import Conditions, simulate


@pytest.fixture(scope="module")
def acquired_run(repo, tmp_path_factory):
    path = tmp_path_factory.mktemp("dims") / "acquired.h5"
    shutil.copy(repo / "sample_data" / "synthetic_1p1mps.h5", path)
    process_run(path)
    return path


@pytest.fixture(scope="module")
def simulated_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("dims") / "simulated.h5"
    simulate(Conditions(speed_mps=2.2, pressure_kpa=5500, depth_mm=25, duration_s=6, seed=3)).write(path)
    return path


@pytest.fixture(params=["acquired", "simulated"])
def run_path(request):
    return request.getfixturevalue(f"{request.param}_run")


def test_processed_opens_in_xarray_with_a_time_axis_in_seconds(run_path):
    p = open_run(run_path).processed
    assert open_run(run_path).source in ("acquired", "simulated")
    with xr.open_dataset(run_path, group="processed", engine="h5netcdf") as ds:   # no phony dimensions needed
        assert set(ds.dims) == {"time_s"}
        assert ds["time_s"].attrs["units"] == "s"
        t = ds["time_s"].values
        np.testing.assert_allclose(t, p.times())
        np.testing.assert_allclose(np.diff(t), 1 / p.sample_rate_hz)            # 100 Hz, from t0_s
        assert t[0] == pytest.approx(p.attrs["t0_s"])
        assert set(ds.data_vars) == set(p.signals)
        for name, values in p.signals.items():
            assert ds[name].dims == ("time_s",) and ds[name].attrs["units"] == p.units(name)
            np.testing.assert_array_equal(ds[name].values, values)
        t1 = float(t[10])
        assert float(ds["ru_accel_z"].sel(time_s=t1)) == p.signals["ru_accel_z"][10]     # labelled selection


@pytest.mark.parametrize("group", ["psd", "coherence"])
def test_spectra_open_in_xarray_on_a_frequency_axis(run_path, group):
    with h5py.File(run_path) as h:                      # read independently of drillrig
        data = {k: v[()] for k, v in h[f"analysis/{group}"].items()}
    with xr.open_dataset(run_path, group=f"analysis/{group}", engine="h5netcdf") as ds:
        assert set(ds.dims) == {"frequency_hz"} and ds["frequency_hz"].attrs["units"] == "Hz"
        np.testing.assert_array_equal(ds["frequency_hz"].values, data["frequency_hz"])
        assert set(ds.data_vars) == set(data) - {"frequency_hz"} and ds.data_vars
        for name in ds.data_vars:
            assert ds[name].dims == ("frequency_hz",)
            np.testing.assert_array_equal(ds[name].values, data[name])


def test_drillrig_reads_signals_not_the_axis(acquired_run):
    run = open_run(acquired_run)
    assert "time_s" not in run.processed.signals
    assert all(not {"DIMENSION_LIST", "REFERENCE_LIST", "CLASS"} & set(a) for a in run.processed.signal_attrs.values())
    assert "frequency_hz" not in Spectrum.from_run(run).psd


def test_processing_again_keeps_the_axes_attached(acquired_run, tmp_path):
    """Same window: the results are overwritten in place (the file's space reused) and stay on their axes;
    another window: a new, shorter time axis."""
    again = tmp_path / "again.h5"
    shutil.copy(acquired_run, again)
    process_run(again)                                    # same layout: in place
    with h5py.File(again) as h:
        ds = h["processed/ru_accel_z"]
        assert ds.dims[0].label == "time_s" and ds.dims[0][0].name == "/processed/time_s"
        assert len(ds.dims[0]) == 1                       # attached once, not once per processing
        assert h["analysis/psd/ru_accel_z"].dims[0][0].name == "/analysis/psd/frequency_hz"
    process_run(again, window_s=(8.0, 20.0))
    n = len(open_run(again).processed.signals["ru_accel_z"])
    with xr.open_dataset(again, group="processed", engine="h5netcdf") as ds:
        assert ds.sizes["time_s"] == n == 1200
        assert float(ds["time_s"][0]) == pytest.approx(8.0, abs=0.01)
