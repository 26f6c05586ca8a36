"""tillage_smoothing: the opener tills its packer's path, smoothing the old furrows more at
greater depth and speed (thesis 4.3.1)."""
import numpy as np
import pytest

from drillrig.effects.tillage_smoothing import tilled_fraction
from drillrig.simulation import Conditions, simulate
from drillrig.simulation.effects import get_effect

from effect_runs import FURROW_WAVELENGTH_M, RU_LINK, band_power, steady


def _cond(v, d):
    return type("C", (), {"speed_mps": v, "depth_mm": d})()


def test_the_tilled_fraction_grows_linearly_with_depth_and_with_the_square_of_speed():
    assert tilled_fraction(25, 0.0, 100, 4.0) == pytest.approx(0.25)
    assert tilled_fraction(50, 0.0, 100, 4.0) == pytest.approx(0.5)
    assert tilled_fraction(25, 4.0, 100, 4.0) == pytest.approx(0.5)          # throw doubles the band at v_throw
    assert tilled_fraction(25, 8.0, 100, 4.0) == pytest.approx(1.0)          # capped: the packer is all in tilled soil


def test_the_packer_sees_the_old_furrows_scaled_and_the_opener_keeps_them(long_inputs):
    rng = np.random.default_rng(3)
    n = 4001

    def prepared():
        inp = long_inputs(n_nodes=n)
        for t in inp.furrow:
            inp.furrow[t] = np.sin(2 * np.pi * inp.x_m / FURROW_WAVELENGTH_M) * 2e-3
            inp.roughness[t] = np.random.default_rng(7).standard_normal(n) * 1e-3
        return inp

    base = prepared()
    surf0, pw0 = base.surfaces()
    no_furrow = prepared()
    no_furrow.furrow_gain = 0.0
    _, pw_rough = no_furrow.surfaces()
    inp = prepared()
    eff = get_effect("tillage_smoothing")
    par = eff.resolve({"smoothed_fraction": 0.8, "cover_depth_mm": 100.0, "throw_speed_mps": 4.0})
    eff.apply(inp, par, _cond(3.3, 50.0), rng)
    g = 1 - 0.8 * tilled_fraction(50.0, 3.3, 100.0, 4.0)
    assert inp.packer_furrow_gain == pytest.approx(g)
    surf, pw = inp.surfaces()
    # Eq. 3.3 is linear: the packer base is the rough part plus g times the furrow part
    np.testing.assert_allclose(pw, pw_rough + g * (pw0 - pw_rough), atol=1e-12)
    np.testing.assert_array_equal(surf[5:8], surf0[5:8])                     # opener tracks untouched


def test_it_homogenises_the_furrow_strength_pattern_in_any_order():
    def strength(effects):
        res = simulate(Conditions(2.2, 5500, 50, 0.5, 2), effects=effects)
        return res.inputs.strength(), res.inputs.surfaces()[1]

    pattern = ("furrow_soil_strength", {"packer_amplitude": 0.3})
    till = ("tillage_smoothing", {"smoothed_fraction": 0.6})
    s_pattern, _ = strength([pattern])
    s_a, pw_a = strength([pattern, till])
    s_b, pw_b = strength([till, pattern])
    np.testing.assert_allclose(s_a, s_b)
    np.testing.assert_allclose(pw_a, pw_b)
    g = 1 - 0.6 * tilled_fraction(50.0, 2.2, 50.0, 4.0)
    for k in (2, 3, 4):                                                     # the packer tracks
        dev0 = s_pattern[k] - s_pattern[k].mean()
        np.testing.assert_allclose(s_a[k] - s_a[k].mean(), g * dev0, atol=1e-12)
    np.testing.assert_array_equal(s_a[5:], s_pattern[5:])


def test_the_furrow_response_falls_more_at_greater_depth_and_speed():
    """Row-unit link power at the furrow pass frequency with the effect over without, same seed:
    the packer's furrow part is scaled by g = 1 - eta phi(d, v), so the ratio lies between the
    ratio with the packer's furrows removed (g = 0) and 1, and falls as phi grows."""
    par = {"smoothed_fraction": 1.0, "cover_depth_mm": 100.0, "throw_speed_mps": 3.0}
    ratio = {}
    for v, d in ((1.1, 25.0), (4.4, 50.0)):
        f0 = v / FURROW_WAVELENGTH_M

        def power(effects, v=v, d=d, f0=f0):
            res = simulate(Conditions(v, 5500, d, 10.0, 1), effects=effects)
            return band_power(steady(res)[:, RU_LINK], 0.9 * f0, 1.1 * f0)

        base = power([])
        ratio[(v, d)] = power([("tillage_smoothing", par)]) / base
        floor = power([("tillage_smoothing", {**par, "cover_depth_mm": 5.0})]) / base      # phi = 1: g = 0
        assert floor - 0.05 <= ratio[(v, d)] <= 1.0, (v, d)
    assert ratio[(4.4, 50.0)] < 0.6 * ratio[(1.1, 25.0)]


@pytest.mark.parametrize("par", [{"smoothed_fraction": 1.0, "cover_depth_mm": 5.0, "throw_speed_mps": 0.5},
                                 {"smoothed_fraction": 0.0, "cover_depth_mm": 500.0, "throw_speed_mps": 20.0}])
def test_stable_over_its_range(par):
    res = simulate(Conditions(4.4, 8275, 50, 2.0, 3), effects=[("tillage_smoothing", par)])
    assert np.isfinite(res.out).all()
