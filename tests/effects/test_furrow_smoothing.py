"""furrow_smoothing: soil thrown from the openers fills the old furrows, more at speed."""
import numpy as np
import pytest

from drillrig.effects.furrow_smoothing import filled_fraction
from drillrig.simulation.effects import get_effect

from effect_runs import FURROW_WAVELENGTH_M, RU_LINK, band_power, run, steady


def test_opener_track_furrows_scaled_by_the_ballistic_fill(long_inputs):
    inputs = long_inputs(n_nodes=1001)
    rng = np.random.default_rng(0)
    for t in inputs.furrow:
        inputs.furrow[t] = rng.standard_normal(1001)
    before = {t: f.copy() for t, f in inputs.furrow.items()}
    eff = get_effect("furrow_smoothing")
    cond = type("C", (), {"speed_mps": 4.0})()
    eff.apply(inputs, eff.resolve({"max_fill": 0.6, "half_fill_speed_mps": 2.0}), cond, rng)
    gain = 1 - 0.6 * 16.0 / (16.0 + 4.0)                                     # v^2 / (v^2 + v_half^2)
    for k in (1, 2, 3):
        np.testing.assert_allclose(inputs.furrow[f"opener_{k}"], gain * before[f"opener_{k}"])
    np.testing.assert_array_equal(inputs.furrow["walking_axle"], before["walking_axle"])
    assert filled_fraction(0.0, 0.6, 2.0) == 0.0 and filled_fraction(1e3, 0.6, 2.0) == pytest.approx(0.6, rel=1e-5)


def test_lowers_the_furrow_frequency_peak_more_at_high_speed():
    """Band power at v/0.359 m relative to baseline: the opener-track furrow part scales by the
    squared gain, the rest (roughness, walking-axle furrows: measured with furrow_input off)
    stays, so ratio ~ r0 + g^2 (1 - r0).  Measured 0.91 (estimate 0.83) at 1.1 m/s, 0.33 (0.25) at 4.4 m/s."""
    ratio = {}
    for v in (1.1, 4.4):
        f0 = v / FURROW_WAVELENGTH_M
        lo, hi = 0.9 * f0, 1.1 * f0
        base = band_power(steady(run(v))[:, RU_LINK], lo, hi)
        smooth = band_power(steady(run(v, [("furrow_smoothing", {})]))[:, RU_LINK], lo, hi)
        no_furrow = band_power(steady(run(v, switches={"furrow_input": False}))[:, RU_LINK], lo, hi)
        ratio[v] = smooth / base
        r0, g = no_furrow / base, 1.0 - filled_fraction(v, 0.8, 3.0)
        assert ratio[v] == pytest.approx(r0 + g ** 2 * (1 - r0), abs=0.15)
    assert ratio[4.4] < ratio[1.1] - 0.3 and ratio[1.1] < 1.0
