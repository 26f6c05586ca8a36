"""furrow_soil_strength: strength multipliers tied to the old furrows (Fig. 4.8) raise the
row-unit response at the furrow pass frequency v / 0.359 m."""
import numpy as np
import pytest

from drillrig.simulation.effects import get_effect

from effect_runs import FURROW_WAVELENGTH_M, RU_LINK, band_power, run, steady


def test_multipliers_follow_the_opener_track_furrows():
    res = run(2.2, [("furrow_soil_strength", {"packer_amplitude": 0.2})], duration_s=0.5)
    for k in (1, 2, 3):
        f = res.inputs.furrow[f"opener_{k}"]
        s = res.inputs.soil_strength[f"packer_{k}"]
        np.testing.assert_allclose(s, 1.0 - 0.2 * f / f.std())           # firm in the old grooves (f < 0)
        assert np.corrcoef(s, f)[0, 1] == pytest.approx(-1.0, abs=1e-9)
    for t in ("walking_axle", "tail_wheel", "opener_1"):
        assert np.all(res.inputs.soil_strength[t] == 1.0)


def test_fig_4_8_default_amplitude():
    """P1 (k 2500, n 0.6) and P2 (k 2600, n 0.65) at 125 kPa: sinkage ratio 9.4/6.8 mm; as a
    strength ratio at the packer soil's n = 0.8 that is +-13 % about the mean, i.e. an
    amplitude of 0.13/sqrt(2) per unit furrow rms."""
    u1, u2 = (125 / 2500) ** (1 / 0.6), (125 / 2600) ** (1 / 0.65)
    assert (u2 - u1) == pytest.approx(0.0026, abs=1e-4)                      # the thesis' 2.6 mm
    half_spread = ((u2 / u1) ** 0.8 - 1) / ((u2 / u1) ** 0.8 + 1)
    assert get_effect("furrow_soil_strength").parameters["packer_amplitude"][0] == pytest.approx(
        half_spread / np.sqrt(2), abs=0.01)


@pytest.mark.parametrize("speed", [1.1, 4.4])
def test_raises_the_response_at_the_furrow_pass_frequency(speed):
    f_furrow = speed / FURROW_WAVELENGTH_M
    base = steady(run(speed))[:, RU_LINK]
    eff = steady(run(speed, [("furrow_soil_strength", {"packer_amplitude": 0.2})]))[:, RU_LINK]
    in_band = band_power(eff, 0.9 * f_furrow, 1.1 * f_furrow) / band_power(base, 0.9 * f_furrow, 1.1 * f_furrow)
    overall = eff.var() / base.var()
    assert in_band > 1.3 and in_band > overall + 0.2
