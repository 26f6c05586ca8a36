"""The engine's grid (diagnosis.selection): a fit at an end of its grid widens it, on arrays, no simulation.

A world whose answer is known in closed form: four units of 30 standardised entries (a Gaussian
likelihood, so the emulator's objective is a sum of squares) and a baseline taken as given, so the
candidate's fit is the least-squares value of the emulator's interpolation alone.
"""
import numpy as np
import pytest

from drillrig.comparison import effect_test, likelihood
from drillrig.comparison.model_pool import Failure
from drillrig.diagnosis.selection import WIDEN_POINTS, SimulatedGrid, _at_bound_reasons, widen_grids

SHAPE = np.tile(np.exp(-0.5 * ((np.linspace(0.0, 12.0, 30) - 6.0) / 2.0) ** 2), (4, 1))   # (units, entries)
BASE = effect_test.Baseline(np.zeros(0), np.zeros(SHAPE.shape + (0,)), likelihood.Gaussian())
STEP_U = 1.0 / 8          # the emulator's profile is evaluated every 1/8 of a segment (effect_test.subgrid)


def linear(v):
    """An effect that adds in proportion to its strength: linear interpolation is exact for it."""
    return 10.0 * v * SHAPE


def saturating(v):
    """An effect whose response flattens with strength (as ln PSD does for added power): linear
    interpolation between grid points reads it weaker than it is, so a fit reads high."""
    return 10.0 * np.log1p(5.0 * v) * SHAPE


def widened(model, values, y, bounds=(0.0, 2.0), fails=lambda v: False):
    def curve(v):
        return Failure("x", f"x = {v:g} failed") if fails(v) else model(v)

    sg = SimulatedGrid("x", list(values), [curve(v) for v in values], 0.0, bounds)
    bf = effect_test.baseline_fit(y[None], BASE, model(0.0))
    fit = widen_grids(y, BASE, bf, {"x": sg}, lambda asks: [curve(v) for _, v in asks])["x"]
    return sg, float(fit.value[0]), _at_bound_reasons(sg, float(fit.u[0]), "x", "mm")


def test_a_strength_beyond_the_grid_s_top_is_fitted_after_extension_and_not_suspect():
    sg, value, reasons = widened(linear, [0.0, 0.2, 0.6], linear(1.6))
    # the next value geometric by 3 holds 1.6; the fit lands within half a profile step of it
    assert [(a["value"], a["why"]) for a in sg.added] == [(pytest.approx(1.8), "extended")]
    assert abs(value - 1.6) <= 0.5 * STEP_U * (1.8 - 0.6) + 1e-9
    assert reasons == []


def test_a_strength_beyond_the_declared_range_stays_suspect_after_the_grid_reaches_and_refines_its_bound():
    sg, value, reasons = widened(linear, [0.0, 0.2, 0.6], linear(2.5))
    # capped at the declared bound, then the last segment halved once: no value outside the range
    assert [(round(a["value"], 9), a["why"]) for a in sg.added] == [(1.8, "extended"), (2.0, "extended"),
                                                                   (1.9, "refined")]
    assert value == pytest.approx(2.0)
    assert reasons == ["x fitted at the bound of its range (x = 2 mm; range 0 .. 2 mm), "
                       "also with its last segment refined at x = 1.9 mm"]
    assert len(sg.added) <= WIDEN_POINTS


def test_refining_the_last_segment_takes_a_strong_saturating_effect_off_the_bound():
    values = [0.0, 2 / 27, 2 / 9, 2 / 3, 2.0]
    truth = 1.9
    # on the last segment the emulator's least-squares share of the way is w = Δf(truth) / Δf(segment)
    # (f = ln(1 + 5v), the shape common): nearer its end than half a profile step, so the fit is the bound
    f = np.log1p(5.0 * np.array([2 / 3, truth, 2.0]))
    assert (f[1] - f[0]) / (f[2] - f[0]) > 1.0 - 0.5 * STEP_U
    sg, value, reasons = widened(saturating, values, saturating(truth))
    assert [(a["value"], a["why"]) for a in sg.added] == [(pytest.approx(4 / 3), "refined")]
    # on the halved segment [4/3, 2] it is inside, within a profile step of the truth
    f = np.log1p(5.0 * np.array([4 / 3, truth, 2.0]))
    w = (f[1] - f[0]) / (f[2] - f[0])
    assert w < 1.0 - 0.5 * STEP_U
    assert abs(value - truth) <= STEP_U * (2.0 - 4 / 3)
    assert reasons == []


def test_a_refinement_that_fails_is_a_failure_but_keeps_the_bound_in_the_grid():
    values = [0.0, 2 / 27, 2 / 9, 2 / 3, 2.0]
    sg, value, reasons = widened(saturating, values, saturating(1.9), fails=lambda v: abs(v - 4 / 3) < 1e-9)
    assert sg.values == values and [v for v, _ in sg.failures()] == [pytest.approx(4 / 3)]
    assert value == pytest.approx(2.0)
    assert reasons == ["x fitted at the bound of its range (x = 2 mm; range 0 .. 2 mm), "
                       "also with its last segment refined at x = 1.33 mm (which failed to simulate)"]


def test_a_fit_beside_a_value_that_failed_is_looked_for_halfway_towards_it():
    # the model fails above 1.0: the initial grid's 2 fails, halfway to it (4/3) fails too, then 1.0 runs
    sg, value, reasons = widened(linear, [0.0, 2 / 9, 2 / 3, 2.0], linear(0.9), fails=lambda v: v > 1.0)
    assert [(round(a["value"], 9), a["why"], a["failed"]) for a in sg.added] == [
        (round(4 / 3, 9), "towards a failure", True), (1.0, "towards a failure", False)]
    assert abs(value - 0.9) <= 0.5 * STEP_U * (1.0 - 2 / 3) + 1e-9
    assert reasons == []
    # where even that is short of the data, halfway again (7/6) fails and the reason names it
    sg, value, reasons = widened(linear, [0.0, 2 / 9, 2 / 3, 2.0], linear(1.5), fails=lambda v: v > 1.0)
    assert [round(a["value"], 9) for a in sg.added] == [round(4 / 3, 9), 1.0, round(7 / 6, 9)]
    assert value == pytest.approx(1.0)
    assert reasons == ["fitted at the largest value that simulated (x = 1 mm); the next one (x = 1.17 mm) failed"]


def tilt(v):
    return 10.0 * v * np.tile(np.linspace(-1.0, 1.0, SHAPE.shape[1]), (SHAPE.shape[0], 1))


@pytest.mark.slow
def test_a_widening_decided_on_the_data_keeps_the_family_wise_rate_at_most_alpha():
    """Data without an effect, a baseline level refitted; the "linear" grid starts far short of its
    range, so the data widen it often.  The null is fitted on the grids the data left, as the engine
    does; beside it, the same data on the grids as they started, whose rate is alpha by construction."""
    models = {"linear": (linear, [0.0, 0.01, 0.03], (0.0, 2.0)),
              "saturating": (saturating, [0.0, 2 / 27, 2 / 9, 2 / 3, 2.0], (0.0, 2.0)),
              "tilt": (tilt, [-0.03, -0.01, 0.0, 0.01, 0.03], (-1.0, 1.0))}
    base = effect_test.Baseline(np.zeros(1), np.ones(SHAPE.shape + (1,)), likelihood.Gaussian())
    x0 = np.zeros(SHAPE.shape)
    rng = np.random.default_rng(7)
    n, n_null, alpha = 1000, 40, 0.05
    p_fixed, p_widened, widened_sets = [], [], 0
    for _ in range(n):
        y = rng.standard_normal(SHAPE.shape)
        replicates = rng.standard_normal((n_null,) + SHAPE.shape)
        bf = effect_test.baseline_fit(y[None], base, x0)
        sgs = {k: SimulatedGrid(k, list(v), [m(x) for x in v], 0.0, b) for k, (m, v, b) in models.items()}
        initial = [sg.usable()[0] for sg in sgs.values()]
        fits = widen_grids(y, base, bf, sgs, lambda asks: [models[k][0](v) for k, v in asks])
        widened_sets += any(sg.added for sg in sgs.values())
        for grids, out in ((initial, p_fixed), ([sg.usable()[0] for sg in sgs.values()], p_widened)):
            thr = effect_test.threshold(effect_test.null_gains(replicates, base, grids, x0), alpha)
            observed = [effect_test.fit_candidate(y[None], base, g, bf) for g in grids] if out is p_fixed \
                else list(fits.values())
            out.append(thr.p_value(max(float(thr.statistic(f)[0]) for f in observed)))
    assert widened_sets > 0.1 * n                    # the rule was exercised
    se = np.sqrt(alpha * (1 - alpha) / n)
    fixed, widened = (np.mean(np.array(p) <= alpha) for p in (p_fixed, p_widened))
    assert abs(fixed - alpha) < 3 * se + 1 / (n_null + 1), fixed
    assert widened <= alpha + 3 * se, (widened, fixed)
