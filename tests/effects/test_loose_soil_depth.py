"""loose_soil_depth: softer soil under the packer the deeper the opener loosened it (thesis 4.3.1)."""
import numpy as np
import pytest

from drillrig.effects.loose_soil_depth import strength_factor
from drillrig.simulation import Conditions, simulate
from drillrig.simulation import integrator as K

from effect_runs import steady

PACKER = 3            # contact index of packer 1


def test_packer_soil_is_scaled_by_the_depth_power_law_and_nothing_else():
    res = simulate(Conditions(2.2, 5500, 50, 0.5, 1), effects=[("loose_soil_depth", {"softening_exponent": 1.0})])
    for k in (1, 2, 3):
        np.testing.assert_allclose(res.inputs.soil_strength[f"packer_{k}"], 0.5)        # (25 / 50)^1
    for t in ("walking_axle", "tail_wheel", "opener_1"):
        np.testing.assert_array_equal(res.inputs.soil_strength[t], 1.0)
    assert strength_factor(25.0, 25.0, 1.7) == 1.0


def test_the_packer_sinks_as_bekkers_rigid_wheel_predicts():
    """Bekker (1969): z0 = [3 W / ((3 - n) k b sqrt(D))]^(2 / (2n + 1)) for a wheel of diameter D
    and width b on p = k z^n soil, so z1/z0 = (W1 k0 / (W0 k1))^(2 / (2n + 1)) for the loads the
    model carries (the load falls too: the row unit sinks and the opener's lift grows)."""
    n = 0.65                                                     # soil.tilled.n
    m = 1.0
    out = {}
    for name, eff in (("base", []), ("loose", [("loose_soil_depth", {"softening_exponent": m})])):
        o = steady(simulate(Conditions(2.2, 5500, 50, 4.0, 1), effects=eff))
        out[name] = (o[:, K.O_SINK + PACKER].mean(), o[:, K.O_FZ + PACKER].mean())
    (z0, w0), (z1, w1) = out["base"], out["loose"]
    k_ratio = strength_factor(50.0, 25.0, m)
    predicted = (w1 / w0 / k_ratio) ** (2 / (2 * n + 1))
    assert z1 / z0 == pytest.approx(predicted, rel=0.15)
    assert z1 > 1.3 * z0 and w1 < w0                             # deeper in, less packer force


@pytest.mark.parametrize("m", [0.0, 2.0])
def test_stable_over_its_range(m):
    res = simulate(Conditions(4.4, 8275, 50, 2.0, 3), effects=[("loose_soil_depth", {"softening_exponent": m,
                                                                                     "reference_depth_mm": 100.0})])
    assert np.isfinite(res.out).all()
