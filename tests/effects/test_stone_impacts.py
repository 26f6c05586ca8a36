"""stone_impacts: Poisson half-sine draft/lift pulses at the openers."""
import numpy as np
import pytest
from scipy.stats import kurtosis

from drillrig.effects.stone_impacts import RESTITUTION, half_sine_pulse
from drillrig.simulation.effects import get_effect
from drillrig.simulation.inputs import EXTERNAL_FORCES

from effect_runs import RU_ACCEL_Z, run, steady


def test_half_sine_pulse_carries_the_impulse():
    p = half_sine_pulse(4, 0.0025, 3.0)
    assert p.sum() * 0.0025 == pytest.approx(3.0) and np.all(p > 0)
    assert p[1] == pytest.approx(p[2]) and p[0] < p[1]


def test_mean_draft_obeys_campbells_theorem(long_inputs):
    """Mean added draft = impacts per second x mean impulse = (rate v) (1 + e) E[m] v."""
    v = 2.0
    inputs = long_inputs(speed=v, n_steps=400_000)           # 1000 s, 2 km of travel
    eff = get_effect("stone_impacts")
    p = eff.resolve({"stones_per_m": 0.5, "mean_stone_mass_kg": 2.0, "vertical_ratio": 0.5})
    eff.apply(inputs, p, type("C", (), {"speed_mps": v})(), np.random.default_rng(3))
    fx = inputs.external_force[:, EXTERNAL_FORCES["opener_1_x"]]
    fz = inputs.external_force[:, EXTERNAL_FORCES["opener_1_z"]]
    expected = 0.5 * v * (1 + RESTITUTION) * 2.0 * v
    assert -fx.mean() == pytest.approx(expected, rel=0.1)                     # rearward
    np.testing.assert_allclose(fz, -0.5 * fx)
    assert np.all(fx <= 0.0)
    assert not np.allclose(fx, inputs.external_force[:, EXTERNAL_FORCES["opener_2_x"]])   # own stones per opener


def test_broadband_excess_grows_about_as_speed_cubed_with_rare_large_events():
    """Force variance ~ (rate v)(impulse ~ v)^2 ~ v^3, so doubling the speed multiplies the
    forcing by 8; the row unit's response to it also changes with speed (opener adhesion,
    the packer meeting the opener's jumps through Eq. 3.3): measured x3.4.  The stone-driven part
    (difference of two runs on one seed) is impulsive: kurtosis far above a Gaussian's 0."""
    eff = [("stone_impacts", {"stones_per_m": 1.0})]
    excess, kurt = {}, {}
    for v in (2.2, 4.4):
        d = steady(run(v, eff))[:, RU_ACCEL_Z] - steady(run(v))[:, RU_ACCEL_Z]
        excess[v], kurt[v] = d.var(), kurtosis(d)
    assert 2.0 < excess[4.4] / excess[2.2] < 16
    assert min(kurt.values()) > 10
