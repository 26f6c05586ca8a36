"""What the model leaves unexplained, and how large the missing input is (issue 9 §4).

First on spectra whose truth is known exactly (Welch estimates of a process with an analytic
PSD plus planted lines: Monte-Carlo checks of detection, false alarms and the stated wavelength
uncertainty), then on the simulator with inputs outside the effect library (benchmarks/power_plugins.py,
registered nowhere): a 1.5 m field undulation and an engine shaking the boom.
"""
import numpy as np
import pytest
from scipy import signal

from drillrig.comparison import metrics
from drillrig.comparison.residual import Unexplained, describe_residual, estimate_input_size
from drillrig.processing.spectra import n_welch_segments
from drillrig.simulation import Conditions
from drillrig.simulation.parameters import machine_lengths_m

from evidence_runs import SIGNALS, SPEEDS_MPS, model_levels, simulate_spectra

LENGTHS = machine_lengths_m()
FS = 100.0
N = 2400                      # 24 s at 100 Hz: 11 Welch segments of 4 s at 50 % overlap
DOF = metrics.welch_dof(11, FS)
SIGMA_DB = float(metrics.db_std(DOF))


# ------------------------------------------------------------------------------------------
# exact spectra: a known PSD, Welch-estimated, plus planted lines
# ------------------------------------------------------------------------------------------
B, A = signal.butter(2, [2.0, 9.0], btype="band", fs=FS)


def _true_psd(f):
    _, h = signal.freqz(B, A, worN=f, fs=FS)
    return 2 * np.abs(h) ** 2 / FS          # one-sided PSD of the filtered unit white noise


def _measured(rng, lines_hz=(), amplitude=0.0, band_gain=None, n=N, shaped=True):
    """Welch PSD (dB) of filtered (``shaped``) or white noise of ``n`` samples plus sinusoids at ``lines_hz``
    (one per run); the model is the exact PSD."""
    t = np.arange(n) / FS
    x = signal.lfilter(B, A, rng.standard_normal(n + 1000))[1000:] if shaped else rng.standard_normal(n)
    for fr in lines_hz:
        x = x + amplitude * np.sin(2 * np.pi * fr * t + rng.uniform(0, 2 * np.pi))
    f, p = signal.welch(x, fs=FS, nperseg=400, noverlap=200)
    if band_gain is not None:
        p = p * np.where((f >= band_gain[0]) & (f < band_gain[1]), band_gain[2], 1.0)
    return f, metrics.to_db(p)


def _dof(n):
    return metrics.welch_dof(n_welch_segments(n, FS), FS)


def _describe(rng, per_run_lines, amplitude=0.0, band_gain=None, n=N, shaped=True, n_signals=1, speeds=SPEEDS_MPS,
              model_n=None, **kw):
    """The residual of ``n_signals`` signals (the lines in the first only) against the exact PSD, or
    (``model_n``) against a model that is itself a Welch estimate of ``model_n`` samples of the same
    process, both sides' dof then given."""
    meas, model = {}, {}
    for k in range(n_signals):
        rows = [_measured(rng, lines if k == 0 else (), amplitude, band_gain, n, shaped) for lines in per_run_lines]
        f = rows[0][0]
        meas[f"s{k}"] = np.array([db for _, db in rows])
        if model_n is None:
            model[f"s{k}"] = np.array([metrics.to_db(_true_psd(f) if shaped else np.full(f.size, 2 / FS))] * len(rows))
        else:
            model[f"s{k}"] = np.array([_measured(rng, (), 0.0, None, model_n, shaped)[1] for _ in per_run_lines])
    if model_n is None:
        return describe_residual(f, meas, model, metrics.db_std(_dof(n)), speeds, LENGTHS, **kw)
    return describe_residual(f, meas, model, None, speeds, LENGTHS, dof=(_dof(n), _dof(model_n)), **kw)


def test_a_line_moving_with_speed_is_found_and_its_stated_wavelength_uncertainty_covers_the_truth(rng):
    """A sinusoid of wavelength 1.5 m (frequency v / 1.5 in each run), ~8 dB over the continuum."""
    wavelength = 1.5
    hits, z = 0, []
    trials = 60
    for _ in range(trials):
        items = _describe(rng, [[v / wavelength] for v in SPEEDS_MPS], amplitude=0.25)
        lines = [u for u in items if u.kind == "speed_proportional"]
        if lines and abs(lines[0].wavelength_m / wavelength - 1) < 0.05:
            hits += 1
            z.append((lines[0].wavelength_m - wavelength) / lines[0].wavelength_uncertainty_m)
    assert hits >= 0.95 * trials
    z = np.array(z)
    assert np.mean(np.abs(z) < 2) >= 0.88          # ±2σ covers ~95 %
    assert abs(np.mean(z)) < 0.35                   # unbiased


def test_pure_noise_leaves_nothing_unexplained_in_at_least_95_percent_of_datasets(rng):
    trials = 60
    false = sum(bool(_describe(rng, [[] for _ in SPEEDS_MPS])) for _ in range(trials))
    assert false <= 0.05 * trials


def test_a_weak_line_below_the_single_run_floor_is_found_on_the_runs_together(rng):
    """Runs of 120 s (0.6 dB scatter per bin) with a 1.5 m line about 2.4 dB over a flat continuum:
    below the single-run floor of 3 dB, so the runs one by one show it rarely; read at one
    wavelength over the four runs it stands out, marked ``stacked``, its wavelength within 5 % and
    its stated uncertainty covering the truth."""
    def found(alpha_stacked, trials=30):
        out = []
        for _ in range(trials):
            items = _describe(rng, [[v / 1.5] for v in SPEEDS_MPS], amplitude=0.11, n=12000, shaped=False,
                              alpha_stacked=alpha_stacked)
            out += [u for u in items if u.kind == "speed_proportional" and abs(u.wavelength_m / 1.5 - 1) < 0.05][:1]
        return out

    together, alone = found(0.05), found(0.0)
    assert len(together) >= 24 and len(alone) <= 6
    assert sum(u.stacked for u in together) >= 0.6 * len(together)     # most only on the runs together
    assert np.mean([abs(u.wavelength_m - 1.5) < 3 * u.wavelength_uncertainty_m for u in together]) >= 0.8


def test_the_search_on_the_runs_together_keeps_its_false_alarm_rate_over_every_wavelength_and_signal(rng):
    """White noise in four signals over four runs: the stacked search looks at every wavelength the
    band allows in each signal; its threshold allows for that, so a line is reported in about 5 % of
    the data sets (binomial 95 % bound at 60), not in most."""
    trials = 60
    false = sum(bool(_describe(rng, [[] for _ in SPEEDS_MPS], n=12000, shaped=False, n_signals=4))
                for _ in range(trials))
    assert false <= 7


def test_against_a_model_that_is_itself_a_short_welch_estimate_the_searches_keep_their_false_alarm_rate(rng):
    """Runs of 16 s against one 12-s model run (ν 13, μ 10: diagnose's small settings), four signals,
    no line anywhere: the residual is Fisher's z, whose upper tail the model's chance notches make
    heavy, and the single-run floor and the search on the runs together are drawn from it: each
    search keeps about 5 %, so a line is reported in at most about 10 % of the data sets (18 of 200
    measured; the bound is binomial at 60).  On a Gaussian null of the same sd, 37 of 200
    (docs/validation.md)."""
    trials = 60
    false = sum(bool([u for u in _describe(rng, [[] for _ in SPEEDS_MPS], n=1600, shaped=False, n_signals=4,
                                           model_n=1200) if u.kind != "broadband"])
                for _ in range(trials))
    assert false <= 10


def test_at_many_dof_the_fisher_z_null_costs_the_weak_line_search_no_power(rng):
    """120-s runs against a 120-s model Welch estimate (ν = μ = 110: Fisher's z is nearly Gaussian),
    a weak 1.5 m line of amplitude 0.13 (about 3 dB): read on the null drawn from both sides' dof it
    is found in as many data sets as on the Gaussian null of the same sd."""
    n, trials = 12000, 30
    hits = {"dof": 0, "gaussian": 0}
    for _ in range(trials):
        rows = [_measured(rng, [v / 1.5], 0.13, None, n, False) for v in SPEEDS_MPS]
        f = rows[0][0]
        meas = {"s0": np.array([db for _, db in rows])}
        model = {"s0": np.array([_measured(rng, (), 0.0, None, n, False)[1] for _ in SPEEDS_MPS])}
        for how, sigma, dof in (("dof", None, (_dof(n), _dof(n))),
                                ("gaussian", float(np.hypot(*metrics.db_std([_dof(n)] * 2))), None)):
            items = describe_residual(f, meas, model, sigma, SPEEDS_MPS, LENGTHS, dof=dof)
            hits[how] += any(u.kind == "speed_proportional" and abs(u.wavelength_m / 1.5 - 1) < 0.05 for u in items)
    assert hits["gaussian"] >= 0.5 * trials             # the case has power to lose
    assert hits["dof"] >= hits["gaussian"] - 3


def _hann_line_excess_db(amplitude, noise_psd, nperseg=400):
    """The excess (dB) a sinusoid of ``amplitude`` on a bin makes over a flat ``noise_psd`` in a Hann
    Welch estimate: its power ``A²/2`` over the window's noise bandwidth ``1.5 fs / nperseg``."""
    return 10 * np.log10(1 + amplitude**2 / 2 / (1.5 * FS / nperseg) / noise_psd)


def test_a_weak_fixed_line_below_the_single_run_floor_is_found_on_the_runs_together_at_its_frequency(rng):
    """A 6.25 Hz sinusoid in every run, 2.6 dB over a flat continuum (analytic, Hann window) in runs of
    120 s: below the single-run floor of 3 dB, read at one frequency over the four runs it stands out,
    at 6.25 ± 0.1 Hz, with its excess, marked ``stacked``; without the search on the runs together it
    is rarely found."""
    expected_db = _hann_line_excess_db(0.11, 2 / FS)
    assert 2.3 < expected_db < 2.9

    def found(alpha_stacked, trials=30):
        out = []
        for _ in range(trials):
            items = _describe(rng, [[6.25] for _ in SPEEDS_MPS], amplitude=0.11, n=12000, shaped=False,
                              alpha_stacked=alpha_stacked)
            out += [u for u in items if u.kind == "fixed_frequency" and abs(u.frequency_hz - 6.25) < 0.3][:1]
        return out

    together, alone = found(0.05), found(0.0)
    assert len(together) >= 24 and len(alone) <= 6
    assert sum(u.stacked for u in together) >= 0.6 * len(together)
    assert np.mean([abs(u.frequency_hz - 6.25) <= 0.1 for u in together]) >= 0.9
    assert np.median([u.excess_db for u in together]) == pytest.approx(expected_db, abs=1.0)


def test_a_fixed_line_on_a_broad_excess_is_a_line_at_its_frequency_and_out_of_the_broadband_range(rng):
    """A +3 dB excess over 2–4 Hz (a mistuned resonance's shoulder) with a line at 2.6 Hz on it, the
    line about 2 dB over the shoulder in each run: the line is reported at 2.6 ± 0.1 Hz and the
    broadband range, if any, is the shoulder's without the line (its excess about the shoulder's)."""
    hits, shoulder = 0, []
    trials = 20
    for _ in range(trials):
        items = _describe(rng, [[2.625] for _ in SPEEDS_MPS], amplitude=0.14, n=12000, shaped=False,
                          band_gain=(2.0, 4.0, 10 ** 0.3))
        lines = [u for u in items if u.kind == "fixed_frequency"]
        hits += bool(lines) and abs(lines[0].frequency_hz - 2.625) <= 0.1
        shoulder += [u.excess_db for u in items if u.kind == "broadband" and u.band_hz[0] <= 2.625 < u.band_hz[1]]
    assert hits >= 0.8 * trials
    assert all(e == pytest.approx(3.0, abs=0.8) for e in shoulder)


def test_a_line_at_a_fixed_frequency_is_fixed_frequency_with_its_frequency():
    rng = np.random.default_rng(5)
    items = _describe(rng, [[7.3] for _ in SPEEDS_MPS], amplitude=0.25)
    assert [u.kind for u in items] == ["fixed_frequency"]
    assert items[0].frequency_hz == pytest.approx(7.3, abs=max(0.03, 3 * items[0].frequency_uncertainty_hz))
    assert items[0].runs == (0, 1, 2, 3)
    assert "fixed frequency" in items[0].hint and not items[0].one_speed


def test_at_one_speed_a_line_is_not_called_fixed_and_its_wavelength_there_gets_the_length_hint():
    """Runs all at 2.2 m/s cannot tell a line moving with speed from a fixed one: a line at the
    opener-to-packer pass (2.2 / 0.66 m) is reported as either, with that wavelength and its hint."""
    rng = np.random.default_rng(8)
    length = LENGTHS["opener_packer_distance"]
    items = _describe(rng, [[2.2 / length]] * 3, amplitude=0.25, speeds=[2.2] * 3)
    (line,) = [u for u in items if u.kind != "broadband"]
    assert line.kind == "fixed_frequency" and line.one_speed
    assert line.wavelength_m == pytest.approx(length, abs=max(0.01, 3 * line.wavelength_uncertainty_m))
    assert "opener" in line.hint and "fixed frequency" not in line.hint
    assert "fixed or moving with speed cannot be told" in line.sentence()


def test_a_broadband_excess_is_a_range_with_its_size_in_db():
    rng = np.random.default_rng(6)
    items = _describe(rng, [[] for _ in SPEEDS_MPS], band_gain=(6.0, 10.0, 10 ** 0.4))   # +4 dB over 6-10 Hz
    assert [u.kind for u in items] == ["broadband"]
    lo, hi = items[0].band_hz
    assert 5.0 <= lo <= 7.0 and 9.0 <= hi <= 11.0
    assert items[0].excess_db == pytest.approx(4.0, abs=1.0)


def test_a_known_length_that_matches_is_a_hint_and_a_near_miss_is_none():
    rng = np.random.default_rng(7)
    circ = LENGTHS["packer_wheel_circumference"]
    on = _describe(rng, [[v / circ] for v in SPEEDS_MPS], amplitude=0.25)[0]
    assert "packer-wheel circumference" in on.hint and "run-out" in on.hint and "not an explanation" in on.hint
    # 1.5 m is 3.8 % from the 1.445 m circumference: more than two standard uncertainties away
    off = _describe(rng, [[v / 1.5] for v in SPEEDS_MPS], amplitude=0.25)[0]
    assert (off.wavelength_m - circ) / off.wavelength_uncertainty_m > 2.5
    assert "circumference" not in off.hint and "no machine length" in off.hint


def test_levels_of_the_wrong_shape_are_named():
    f = np.arange(0, 50.25, 0.25)
    with pytest.raises(Exception, match="sigma_db.*'a'"):
        describe_residual(f, {"a": np.zeros((4, f.size))}, {"a": np.zeros((4, f.size))}, np.ones(3), SPEEDS_MPS,
                          LENGTHS)


# ------------------------------------------------------------------------------------------
# the simulator with inputs outside the library
# ------------------------------------------------------------------------------------------
UNDULATION = ("power_plugins:FieldUndulation", {"wavelength_m": 1.5, "amplitude_m": 0.003})
BOOM = ("power_plugins:BoomVibration", {"frequency_hz": 7.3, "force_n": 800.0})
AMPLITUDE_FACTOR = 1.5        # the input estimate is within this factor of the truth


def _residual_of(effect, seed):
    levels, model_sigma, f = model_levels()
    spec = simulate_spectra(SPEEDS_MPS, (seed,), effects=[effect] if effect else [])
    meas = {s: np.array([metrics.to_db(x.psd[s]) for x in spec]) for s in SIGNALS}
    sigma = np.hypot(model_sigma * np.sqrt(2), model_sigma)   # one measured run; a 2-seed model median
    return f, meas, describe_residual(f, meas, levels, sigma, SPEEDS_MPS, LENGTHS)


def _conditions():
    return [Conditions(v, 5500.0, 25.0, 24.0) for v in SPEEDS_MPS]


def test_a_field_undulation_outside_the_library_is_unexplained_with_its_wavelength_and_amplitude():
    f, meas, items = _residual_of(UNDULATION, 7500)
    lines = [u for u in items if u.kind != "broadband" and not u.stacked]
    assert len(lines) == 1, [u.sentence() for u in items]
    u = lines[0]
    # what the runs show only together is weaker (the undulation also moves the opener-packer lines)
    assert all(w.excess_db < u.excess_db for w in items if w.stacked)
    assert u.kind == "speed_proportional"
    assert abs(u.wavelength_m / 1.5 - 1) < 0.05
    assert abs(u.wavelength_m - 1.5) < 3 * u.wavelength_uncertainty_m
    assert len(u.signals) >= 2 and len(u.runs) >= 3
    assert "circumference" not in u.hint              # 1.5 m is no machine length
    est = estimate_input_size(u, _conditions(), f, meas, seeds=(0,))
    assert est["units"] == "mm" and est["quantity"] == "terrain amplitude"
    assert 3.0 / AMPLITUDE_FACTOR < est["value"] < 3.0 * AMPLITUDE_FACTOR, est
    assert u.input_estimate is est and "mm" in u.sentence()
    assert "add_height" in est["plugin"]


def test_an_engine_shaking_the_boom_is_a_fixed_frequency_force_of_its_size():
    f, meas, items = _residual_of(BOOM, 7600)
    lines = [u for u in items if u.kind != "broadband"]
    assert [u.kind for u in lines] == ["fixed_frequency"], [u.sentence() for u in items]
    u = lines[0]
    assert u.frequency_hz == pytest.approx(7.3, rel=0.02)
    assert "boom_accel_z" in u.signals
    est = estimate_input_size(u, _conditions(), f, meas, seeds=(0,), force_point="boom_z")
    assert est["units"] == "N"
    assert 800.0 / AMPLITUDE_FACTOR < est["value"] < 800.0 * AMPLITUDE_FACTOR, est


def test_the_baseline_model_against_itself_leaves_no_line_unexplained():
    _, _, items = _residual_of(None, 7700)
    assert not [u for u in items if u.kind != "broadband"], [u.sentence() for u in items]


def test_a_broadband_item_has_no_size_to_probe():
    u = Unexplained("broadband", ("ru_accel_z",), 4.0, 8.0, band_hz=(6.0, 10.0))
    with pytest.raises(Exception, match="broadband"):
        estimate_input_size(u, _conditions(), np.arange(0, 50.25, 0.25), {})
