"""Lines the calibration must not swallow (issue 28 §2): a resonance a calibration moves onto an
unexplained line is said, with the line's frequency and the resonance's before and after.

On spectra whose truth is known (Welch estimates of noise through a resonator of analytic
response, a sinusoid planted beside it; the models before and after "calibration" the analytic
resonator at two frequencies), then on the simulator with a force outside the library on the boom.
"""
import numpy as np
import pytest
from scipy import signal

from drillrig.comparison import lines, metrics
from drillrig.comparison.residual import describe_residual, estimate_input_size
from drillrig.simulation import Conditions
from drillrig.simulation.parameters import machine_lengths_m

from evidence_runs import SIGNALS, SPEEDS_MPS, model_levels, simulate_spectra

LENGTHS = machine_lengths_m()
FS = 100.0
N = 12000                     # 120 s at 100 Hz
LINE_HZ = 2.6


def _resonator_psd(f, f0, q=4.0):
    """One-sided PSD of unit white noise through a second-order resonator at ``f0`` (peak gain 1)."""
    b, a = signal.iirpeak(f0, q, fs=FS)
    _, h = signal.freqz(b, a, worN=f, fs=FS)
    return 2 * np.abs(h) ** 2 / FS


def _runs(rng, f0, amplitude):
    """Welch levels (dB) of four runs: noise through the resonator at ``f0`` plus a ``LINE_HZ`` sinusoid."""
    b, a = signal.iirpeak(f0, 4.0, fs=FS)
    t = np.arange(N) / FS
    rows = []
    for _ in SPEEDS_MPS:
        x = signal.lfilter(b, a, rng.standard_normal(N + 1000))[1000:]
        x = x + amplitude * np.sin(2 * np.pi * LINE_HZ * t + rng.uniform(0, 2 * np.pi))
        f, p = signal.welch(x, fs=FS, nperseg=400, noverlap=200)
        rows.append(metrics.to_db(p))
    return f, {"s0": np.array(rows)}


def _read(rng, amplitude, after_hz, truth_hz=3.08):
    """The residual before (model = the truth's resonator) and after a calibration that put the
    resonance at ``after_hz``; what :func:`lines.swallowed_by_calibration` makes of them."""
    f, meas = _runs(rng, truth_hz, amplitude)
    before = {"s0": np.array([metrics.to_db(_resonator_psd(f, truth_hz))] * len(SPEEDS_MPS))}
    after = {"s0": np.array([metrics.to_db(_resonator_psd(f, after_hz))] * len(SPEEDS_MPS))}
    sigma = metrics.db_std(metrics.welch_dof((N - 400) // 200 + 1, FS))
    b = describe_residual(f, meas, before, sigma, SPEEDS_MPS, LENGTHS)
    a = describe_residual(f, meas, after, sigma, SPEEDS_MPS, LENGTHS)
    return b, a, lines.swallowed_by_calibration(f, before, after, b, a)


def test_the_resonator_and_the_line_are_what_the_cases_say():
    """The planted line stands about 6 dB over the resonator's shoulder (analytic), and a resonator
    moved from 3.08 to 2.85 Hz is that much higher at the line: the line is the calibration's to swallow."""
    f = np.array([LINE_HZ])
    rose = metrics.to_db(_resonator_psd(f, 2.85) / _resonator_psd(f, 3.08))[0]
    line = metrics.to_db(1 + 0.5 * 0.12**2 / (1.5 * FS / 400) / _resonator_psd(f, 3.08))[0]
    assert rose > 2.0 and 4.0 < line < 8.0


def test_a_resonance_moved_onto_a_line_is_said_with_both_frequencies(rng):
    hits = 0
    trials = 10
    for _ in range(trials):
        b, a, out = _read(rng, 0.12, after_hz=2.85)
        sw = [u for u in out if u.swallowed_by_calibration]
        if not sw:
            continue
        u = sw[0]
        info = u.swallowed_by_calibration
        hits += (abs(u.frequency_hz - LINE_HZ) <= 0.1 and info["resonance_before_hz"] == pytest.approx(3.08, abs=0.05)
                 and info["resonance_after_hz"] == pytest.approx(2.85, abs=0.05) and info["model_rose_db"] > 1.0)
        assert (f"from {info['resonance_before_hz']:.2f} to {info['resonance_after_hz']:.2f} Hz towards this line"
                in u.sentence())
        assert u.to_json()["swallowed_by_calibration"]["signal"] == "s0"
        assert "mistuned" not in u.hint           # not the resonance's own excess: an input outside
    assert hits >= 0.9 * trials


def test_a_calibration_that_moved_no_resonance_onto_the_line_swallowed_nothing(rng):
    """Controls: no line (the resonance moved, nothing to swallow), and a resonance moved away from
    the line (the line stays and is said plainly)."""
    for _ in range(5):
        _, _, out = _read(rng, 0.0, after_hz=2.85)
        assert not [u for u in out if u.swallowed_by_calibration]
        _, a, out = _read(rng, 0.12, after_hz=3.3)
        assert not [u for u in out if u.swallowed_by_calibration]
        assert [u for u in out if u.kind == "fixed_frequency" and abs(u.frequency_hz - LINE_HZ) <= 0.1]


# ------------------------------------------------------------------------------------------
# the simulator: a force at a fixed frequency on the boom, beside its resonance
# ------------------------------------------------------------------------------------------
BOOM_FORCE_N = 1500.0       # 5-17 dB above the model in boom_accel_z (the case)


def test_a_force_on_the_boom_beside_its_resonance_is_a_fixed_line_with_its_frequency_and_force():
    levels, model_sigma, f = model_levels()
    spec = simulate_spectra(SPEEDS_MPS, (7610,), effects=[("power_plugins:BoomVibration",
                                                           {"frequency_hz": LINE_HZ, "force_n": BOOM_FORCE_N})])
    meas = {s: np.array([metrics.to_db(x.psd[s]) for x in spec]) for s in SIGNALS}
    sigma = np.hypot(model_sigma * np.sqrt(2), model_sigma)
    items = describe_residual(f, meas, levels, sigma, SPEEDS_MPS, LENGTHS)
    near = [u for u in items if u.kind == "fixed_frequency" and abs(u.frequency_hz / LINE_HZ - 1) < 0.05]
    assert near, [u.sentence() for u in items]
    u = near[0]
    assert abs(u.frequency_hz - LINE_HZ) <= 0.1 and "boom_accel_z" in u.signals
    assert not [w for w in items if w.kind == "broadband" and w.band_hz[0] <= LINE_HZ < w.band_hz[1]]
    assert lines.force_point(u.signals) == "boom_z"
    est = estimate_input_size(u, [Conditions(v, 5500.0, 25.0, 24.0) for v in SPEEDS_MPS], f, meas, seeds=(0,),
                              force_point=lines.force_point(u.signals))
    assert BOOM_FORCE_N / 1.5 < est["value"] < BOOM_FORCE_N * 1.5, est


@pytest.mark.slow
def test_diagnose_leaves_the_force_unclaimed_and_reports_its_frequency_and_force(tmp_path):
    """End to end: field-like runs with the boom force, a calibration free to move the boom's mass
    (the resonance it could pull onto the line); no library effect is claimed, and the line is in
    diagnose's JSON with its frequency within 5 % and its force within a factor 1.5 — said as taken
    in by the calibration when the calibration moved the resonance onto it."""
    from drillrig.datasets.hidden import HiddenDataset, write_hidden_dataset
    from drillrig.diagnosis import diagnose

    spec = HiddenDataset("boom_force", "power_plugins:BoomVibration", {"frequency_hz": LINE_HZ,
                                                                        "force_n": BOOM_FORCE_N}, first_seed=9800)
    runs = write_hidden_dataset(tmp_path, spec, steady_s=16.0)
    d = diagnose(runs, ["residue_clumps"], seeds=(0,), max_duration_s=12.0, grid_points=3, bootstrap=20,
                 power_replicates=0, max_effects=1, workers=2, progress=False, calibrate_params=("masses.boom_kg",))
    assert not d.selected, d.table()
    rows = [u for u in d.to_json()["unexplained"]
            if u["kind"] == "fixed_frequency" and abs(u["frequency_hz"] / LINE_HZ - 1) <= 0.05]
    assert rows, d.table()
    est = rows[0]["input_estimate"]
    assert est["units"] == "N" and BOOM_FORCE_N / 1.5 < est["value"] < BOOM_FORCE_N * 1.5, rows[0]["text"]
    assert all(u["text"] in d.sentences() for u in rows if u["swallowed_by_calibration"])
