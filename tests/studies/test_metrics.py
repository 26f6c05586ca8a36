"""Per-run metrics against analytic signals."""
import numpy as np
import pytest

from drillrig.simulation.parameters import machine_lengths_m
from drillrig.studies.metrics import RunData, compute_metrics

FS = 100.0
T = np.arange(0, 60, 1 / FS)


def _data(ru, depth=None, speed=2.2, **extra):
    n = ru.size
    sig = {"ru_accel_z": ru, "sf_accel_z": 0.5 * ru, "pw_force": np.full(n, -3000.0) + 10 * np.sin(T[:n]), **extra}
    return RunData("t", speed, sig, depth)


def test_variance_of_a_sine_is_half_its_squared_amplitude_inside_the_ci():
    m = compute_metrics(_data(3.0 * np.sin(2 * np.pi * 4.0 * T)), ["ru_accel_variance", "sf_accel_variance"])
    assert m["ru_accel_var"] == pytest.approx(4.5, rel=1e-3)
    assert m["ru_accel_var_ci_low"] < 4.5 < m["ru_accel_var_ci_high"]
    assert m["sf_accel_var"] == pytest.approx(4.5 / 4, rel=1e-3)


def test_opener_depth_mean_and_sd_in_mm():
    s = np.sin(2 * np.pi * 0.5 * T)   # 30 whole periods: mean 0, variance 1/2
    depth = np.vstack([0.025 + 0.002 * s, 0.03 + 0.004 * s, np.full(T.size, 0.03)])
    m = compute_metrics(_data(s, depth), ["opener_depth"])
    assert m["opener_depth_mean_mm"] == pytest.approx(25.0, abs=1e-3)
    assert m["opener_depth_sd_mm"] == pytest.approx(2 / np.sqrt(2), rel=1e-3)
    assert m["opener_depth_sd_all_mm"] == pytest.approx(np.sqrt((2 + 8 + 0) / 3), rel=1e-3)


def test_measured_runs_have_no_opener_depth():
    m = compute_metrics(_data(np.sin(T)), ["opener_depth"])
    assert np.isnan(m["opener_depth_sd_mm"])


def test_peaks_are_found_at_the_sine_frequencies_highest_first():
    rng = np.random.default_rng(0)
    x = 2 * np.sin(2 * np.pi * 6.25 * T) + np.sin(2 * np.pi * 3.5 * T) + 0.05 * rng.standard_normal(T.size)
    m = compute_metrics(_data(x), ["ru_peaks"])
    assert (m["ru_peak1_hz"], m["ru_peak2_hz"]) == (6.25, 3.5)


def test_peak_contribution_of_a_pure_furrow_tone():
    v = 2.2
    lengths = machine_lengths_m()
    f_furrow = v / lengths["furrow_spacing_along_travel"]
    x = np.sin(2 * np.pi * f_furrow * T)
    m = compute_metrics(_data(x, speed=v), ["peak_contribution"])
    assert m["furrow_share_pct"] > 75.0
    assert m["opener_packer_share_pct"] < 1.0
    assert m["peak_contribution_difference_pct"] == pytest.approx(m["furrow_share_pct"] - m["opener_packer_share_pct"])
    assert v / lengths["opener_packer_distance"] < f_furrow - 1.0


def test_peak_contribution_uses_the_run_s_own_machine_lengths():
    v, spacing_m = 2.2, 0.5          # a field whose furrows lie 0.5 m apart along travel
    x = np.sin(2 * np.pi * (v / spacing_m) * T)
    lengths = {**machine_lengths_m(), "furrow_spacing_along_travel": spacing_m}
    d = _data(x, speed=v)
    own = compute_metrics(RunData(d.run_id, v, d.signals, None, lengths_m=lengths), ["peak_contribution"])
    default = compute_metrics(d, ["peak_contribution"])
    assert own["furrow_share_pct"] > 75.0 > default["furrow_share_pct"]


def test_packer_force_mean():
    m = compute_metrics(_data(np.sin(T)), ["pw_force"])
    assert m["pw_force_mean_n"] == pytest.approx(-3000.0 + 10 * np.mean(np.sin(T)))
