"""velocity_dependent_sinkage: faster loading -> stiffer soil -> less sinkage, more so at speed."""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from drillrig.simulation import integrator as K

from effect_runs import run, steady

M_RATE, W_REF = 0.1, 0.1
WA_FRONT = 0          # contact index of the front walking-axle wheel


def front_arc_ratio(v, u0, radius, n):
    """Quasi-static estimate: a rigid wheel rolling at v loads the soil over its front arc at
    w = v x / sqrt(R^2 - x^2); with p = k u^n ((w_ref + w)/w_ref)^m and the same load, the
    sinkage ratio u/u0 solves int_front k s^n f dx = int_front k s0^n dx (s the local sinkage)."""
    def load(u, rate):
        def p(x):
            s = u - (radius - np.sqrt(radius ** 2 - x ** 2))
            f = ((W_REF + v * x / np.sqrt(radius ** 2 - x ** 2)) / W_REF) ** M_RATE if rate else 1.0
            return max(s, 0.0) ** n * f
        return quad(p, 0.0, np.sqrt(2 * radius * u))[0]
    target = load(u0, False)
    return brentq(lambda u: load(u, True) - target, 0.2 * u0, u0) / u0


@pytest.fixture(scope="module")
def sinkage_ratios():
    eff = [("velocity_dependent_sinkage", {"sinkage_rate_exponent": M_RATE, "reference_speed_mps": W_REF})]
    out = {}
    for v in (1.1, 4.4):
        base, rate = run(v, duration_s=6.0), run(v, eff, duration_s=6.0)
        u0 = steady(base)[:, K.O_SINK:K.O_SINK + K.N_CONTACT].mean(axis=0)
        u1 = steady(rate)[:, K.O_SINK:K.O_SINK + K.N_CONTACT].mean(axis=0)
        out[v] = (u0, u1 / u0, base.params)
    return out


def test_every_tire_sinks_less_and_less_at_higher_speed(sinkage_ratios):
    r_slow, r_fast = sinkage_ratios[1.1][1], sinkage_ratios[4.4][1]
    assert np.all(r_slow < 0.99) and np.all(r_fast < r_slow - 0.02)


def test_walking_axle_sinkage_matches_the_rolling_front_arc_estimate(sinkage_ratios):
    """Measured 0.945 / 0.886 against the estimate's 0.941 / 0.877 at 1.1 / 4.4 m/s."""
    for v, (u0, ratio, p) in sinkage_ratios.items():
        est = front_arc_ratio(v, u0[WA_FRONT], p["tires.walking_axle.radius_m"], p["soil.field.n"])
        assert ratio[WA_FRONT] == pytest.approx(est, abs=0.015)


def test_static_state_is_unchanged():
    """At rest there is no loading rate: the static sinkage is the baseline's."""
    base = run(2.2, duration_s=0.5)
    rate = run(2.2, [("velocity_dependent_sinkage", {"sinkage_rate_exponent": 0.3})], duration_s=0.5)
    np.testing.assert_allclose(rate.static.sinkage_m, base.static.sinkage_m, rtol=1e-6)
