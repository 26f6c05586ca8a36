"""The ground-speed factor (true / set speed) from the lines of known length (issue 9 §5).

The runs that must give the factor are made by moving the simulated machine at 0.92 × the speed
written in their /meta (a tractor whose display reads 8 % high), and played back as field-like
raw runs through the unmodified processing pipeline; the model they are compared with runs at
the set speeds on other terrain seeds.
"""
import numpy as np
import pytest
from scipy import signal

from drillrig.acquisition.cli import play_back
from drillrig.comparison import metrics
from drillrig.comparison.ground_speed import estimate_ground_speed_factor, peak_frequency
from drillrig.datasets.hidden import HiddenDataset, write_hidden_dataset
from drillrig.processing import process_run
from drillrig.processing.results import Spectrum
from drillrig.runfile import open_run
from drillrig.simulation import Conditions, simulate_many
from drillrig.simulation.parameters import machine_lengths_m

from evidence_runs import SIGNALS, SPEEDS_MPS, model_levels, simulate_spectra, spectrum_of

LENGTHS = machine_lengths_m()
SLOW = 0.92


# ------------------------------------------------------------------------------------------
# the peak-frequency kernel, against analytic and Monte-Carlo truths
# ------------------------------------------------------------------------------------------
def test_the_quadratic_fit_finds_the_vertex_of_a_gaussian_line_between_bins():
    f = np.arange(0, 50, 0.25)
    for centre in (7.03, 7.125, 7.2):
        db = 10 * np.log10(1e-3 + np.exp(-0.5 * ((f - centre) / 0.4) ** 2))   # Gaussian line on a floor
        pk = peak_frequency(f, db, int(np.argmax(db)), sigma_db=0.5)
        assert pk.frequency_hz == pytest.approx(centre, abs=0.01)
        assert 0 < pk.uncertainty_hz < 0.25


def test_the_stated_peak_frequency_uncertainty_covers_welch_estimates_of_a_resonant_process(rng):
    """An AR(2) process has a known spectral peak; over many Welch estimates (24 s, 0.25 Hz, Hann,
    50 %: the processing code's settings) the fitted peak falls within ±1 stated σ about 68 % of
    the time and its scatter matches the stated σ."""
    fs, fn, zeta = 100.0, 6.1, 0.04
    w0 = 2 * np.pi * fn / fs
    a = [1, -2 * np.exp(-zeta * w0) * np.cos(w0 * np.sqrt(1 - zeta**2)), np.exp(-2 * zeta * w0)]
    w, h = signal.freqz([1], a, worN=200000, fs=fs)
    true_peak = w[np.argmax(np.abs(h))]
    z, sd = [], []
    for _ in range(300):
        x = signal.lfilter([1], a, rng.standard_normal(2400 + 500))[500:]
        f, p = signal.welch(x, fs=fs, nperseg=400, noverlap=200)
        db = metrics.to_db(p)
        k = int(np.argmax(np.where((f > 4) & (f < 8), db, -np.inf)))
        dof = metrics.welch_dof(11, fs)
        pk = peak_frequency(f, db, k, float(metrics.db_std(dof)), metrics.bin_correlation(0.25, 0.25))
        z.append((pk.frequency_hz - true_peak) / pk.uncertainty_hz)
        sd.append(pk.uncertainty_hz)
    z = np.array(z)
    assert abs(np.mean(z)) < 0.2                              # unbiased
    assert 0.6 <= np.mean(np.abs(z) < 1) <= 0.8               # ±1σ holds ~68 %
    assert 0.8 < np.std(z) < 1.25                             # the stated σ is the scatter
    assert np.median(sd) < 0.1                                # well below the 0.25 Hz bin


def test_without_model_spectra_lines_at_h_v_over_l_give_their_factor():
    """Analytic spectra: Gaussian lines at k v / L on a smooth background; the reference is h v / L."""
    f = np.arange(0, 50.25, 0.25)
    k_true = 1.05
    specs = []
    for v in SPEEDS_MPS:
        centres = [k_true * v / LENGTHS["furrow_spacing_along_travel"],
                   k_true * v / LENGTHS["opener_packer_distance"]]
        p = 1e-2 / (1 + f**2) + sum(np.exp(-0.5 * ((f - c) / (0.06 * c)) ** 2) for c in centres)
        specs.append(Spectrum(f, {s: p for s in SIGNALS}, {}, 0.25, 0.5, "hann", 11))
    g = estimate_ground_speed_factor(SPEEDS_MPS, specs, LENGTHS)
    assert g.value == pytest.approx(k_true, abs=0.004)
    assert g.n_used >= 6


# ------------------------------------------------------------------------------------------
# simulated runs through the acquisition file format and the processing pipeline
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def slow_raw_runs(tmp_path_factory):
    """Runs whose machine moved at 0.92 × the speed in their /meta: field-like raw runs recorded
    through the simulated cDAQ (nidaqmx over gRPC) and processed by the pipeline."""
    d = tmp_path_factory.mktemp("slow")
    spec = HiddenDataset("slow", None, first_seed=7100, speed_factor=SLOW)
    return [play_back(f, d / f"acquired_{f.name}") for f in write_hidden_dataset(d, spec, steady_s=24.0)]


def test_a_run_made_8_percent_slower_than_its_metadata_gives_its_factor(slow_raw_runs):
    for p in slow_raw_runs:
        process_run(p)                   # the operator's markers are not in the signals: the window is detected
    runs = [open_run(p) for p in slow_raw_runs]
    assert [r.meta["speed_mps"] for r in runs] == list(SPEEDS_MPS)     # the files say the set speed
    levels, model_sigma, _ = model_levels()
    g = estimate_ground_speed_factor([r.meta["speed_mps"] for r in runs], [Spectrum.from_run(r) for r in runs],
                                     LENGTHS, model_spectra=levels, model_sigma_db=model_sigma)
    assert abs(g.value - SLOW) <= 2 * g.uncertainty, g
    assert g.uncertainty < 0.02, g                    # precise enough to act on
    assert g.differs(), g                             # and 1 is excluded
    used = [li for li in g.lines if li.used]
    assert {li.run_index for li in used} == {0, 1, 2, 3}   # every speed contributes
    assert {li.line for li in used} >= {"furrow_spacing_along_travel"}


def test_a_run_at_its_set_speed_gives_a_factor_consistent_with_one():
    levels, model_sigma, _ = model_levels()
    meas = simulate_spectra(SPEEDS_MPS, (7200,))
    g = estimate_ground_speed_factor(SPEEDS_MPS, meas, LENGTHS, model_spectra=levels, model_sigma_db=model_sigma)
    assert abs(g.value - 1.0) <= 2 * g.uncertainty, g
    assert not g.differs(), g
    assert g.uncertainty < 0.02


def test_a_spurious_peak_and_a_missing_line_do_not_move_the_factor():
    """In one run a strong tone sits 8 % above the furrow line's reference in every signal (the
    estimator's first look takes the most prominent peak there); in another run the furrows are
    off, so the furrow line is missing.  The factor stays within its uncertainty of the truth and
    the tone's line is not used."""
    levels, model_sigma, f = model_levels()
    conds = [Conditions(SLOW * v, 5500.0, 25.0, 24.0, 7300 + i) for i, v in enumerate(SPEEDS_MPS)]
    results = simulate_many(conds, workers=2)
    no_furrow = simulate_many([conds[2]], workers=1, switches={"furrow_input": False})[0]
    specs = []
    tone_hz = 1.08 * SPEEDS_MPS[1] / LENGTHS["furrow_spacing_along_travel"]
    for i, res in enumerate(results):
        proc = (no_furrow if i == 2 else res).processed()
        if i == 1:
            t = np.arange(proc["ru_accel_z"].size) / 100.0
            for sig in SIGNALS:
                proc[sig] = proc[sig] + 3 * np.std(proc[sig]) * np.sin(2 * np.pi * tone_hz * t)
        specs.append(spectrum_of(proc))
    g = estimate_ground_speed_factor(SPEEDS_MPS, specs, LENGTHS, model_spectra=levels, model_sigma_db=model_sigma)
    assert abs(g.value - SLOW) <= 2 * g.uncertainty, g
    assert g.differs()
    at_tone = [li for li in g.lines if li.used and abs(li.frequency_hz - tone_hz) < 0.15]
    assert not at_tone, [li for li in g.lines if li.run_index == 1]


def test_a_spectrum_without_the_signals_asked_for_is_named_in_the_error():
    f = np.arange(0, 50.25, 0.25)
    spec = Spectrum(f, {"ru_accel_z": np.ones_like(f)}, {}, 0.25, 0.5, "hann", 11, "run42")
    with pytest.raises(Exception, match="pw_force.*run42"):
        estimate_ground_speed_factor([2.2], [spec], LENGTHS)


def test_the_known_lengths_may_be_named_by_their_report_labels():
    from drillrig.simulation.parameters import MACHINE_LENGTH_LABELS

    f = np.arange(0, 50.25, 0.25)
    specs = []
    for v in SPEEDS_MPS:
        c = v / LENGTHS["furrow_spacing_along_travel"]
        specs.append(Spectrum(f, {s: 1e-2 / (1 + f**2) + np.exp(-0.5 * ((f - c) / (0.06 * c)) ** 2) for s in SIGNALS},
                              {}, 0.25, 0.5, "hann", 11))
    labelled = {MACHINE_LENGTH_LABELS[k]: v for k, v in LENGTHS.items()}
    g = estimate_ground_speed_factor(SPEEDS_MPS, specs, labelled)
    assert g.value == pytest.approx(1.0, abs=0.004)
    assert {li.line for li in g.lines if li.used} == {"furrow_spacing_along_travel"}


# ------------------------------------------------------------------------------------------
# one factor per run
# ------------------------------------------------------------------------------------------
PER_RUN = (1.08, 0.93, 1.06, 0.94)        # true / set speed of the runs at 1.1, 2.2, 3.3, 4.4 m/s


@pytest.fixture(scope="module")
def runs_off_by_speed():
    """Runs whose machine moved 6-8 % faster or slower than the set speed their metadata give, a
    different factor at each speed (on terrain seeds the model never sees), 48 s steady each; the
    model they are compared with runs as long, four seeds at each set speed."""
    conds = [Conditions(k * v, 5500.0, 25.0, 48.0, 7400 + i) for i, (k, v) in enumerate(zip(PER_RUN, SPEEDS_MPS))]
    return [spectrum_of(r.processed(), f"run{i}") for i, r in enumerate(simulate_many(conds, workers=2))]


def test_each_run_gets_its_own_factor(runs_off_by_speed):
    """Every run's factor is its own within its uncertainty, precise enough to exclude 1 (with a
    weak prior about 1), where one factor for all runs is wrong for most of them."""
    levels, model_sigma, _ = model_levels(seeds=(0, 1, 2, 3), duration_s=48.0)
    from drillrig.comparison.ground_speed import estimate_ground_speed_factors

    per_run = estimate_ground_speed_factors(SPEEDS_MPS, runs_off_by_speed, LENGTHS, model_spectra=levels,
                                            model_sigma_db=model_sigma, prior_sd=0.075)
    assert len(per_run) == len(PER_RUN)
    for g, k in zip(per_run, PER_RUN):
        assert abs(g.value - k) <= 2 * g.uncertainty, (k, g)
        assert g.differs() and g.uncertainty < 0.035 and g.n_used >= 1, g     # 6-8 % off, and 1 excluded
    # one factor for all cannot be right for runs that are off in both directions
    pooled = estimate_ground_speed_factor(SPEEDS_MPS, runs_off_by_speed, LENGTHS, model_spectra=levels,
                                          model_sigma_db=model_sigma)
    assert pooled.birge_ratio > 2, pooled          # its lines scatter beyond their precision about it
    assert sum(abs(pooled.value - k) > 2 * pooled.uncertainty for k in PER_RUN) >= 2, pooled


def test_diagnose_runs_each_run_at_its_own_factor(runs_off_by_speed):
    """Diagnose's ground speed is per run: each run's factor (with its prior about 1) used where it
    excludes 1, the model runs at it, and the next compare command carries that run's factor."""
    from drillrig.comparison.targets import MeasuredRun, SpectralTarget
    from drillrig.comparison.words import ground_speed_text
    from drillrig.diagnosis.runs import Diagnosis, Settings, estimate_ground_speed

    levels, _, _ = model_levels(seeds=(0, 1, 2, 3), duration_s=48.0)
    runs = [MeasuredRun(f"run{i}.h5", f"run{i}", v, 5500.0, 25.0, (0.0, 48.0), spec)
            for i, (v, spec) in enumerate(zip(SPEEDS_MPS, runs_off_by_speed))]
    target = SpectralTarget(runs, signals=SIGNALS)
    n = target.frequency_hz_full.size
    model = np.array([[metrics.from_db(levels[sig][i][:n]) for sig in SIGNALS] for i in range(len(runs))])
    g = estimate_ground_speed(target, model, target.model_dof(4), LENGTHS, Settings())
    assert [r["run_id"] for r in g["per_run"]] == ["run0", "run1", "run2", "run3"] and g["used"]
    for r, k, used in zip(g["per_run"], PER_RUN, g["factors"]):
        assert abs(r["value"] - k) <= 2 * r["uncertainty"] and r["used"] and used == r["value"], r
    moved = target.with_model_runs(speed_factor=g["factors"]).conditions()
    assert [c.speed_mps for c in moved] == pytest.approx([k * v for k, v in zip(g["factors"], SPEEDS_MPS)])
    d = Diagnosis([{"run_id": r.run_id, "path": r.path, "speed_mps": r.speed_mps} for r in runs], Settings(), [], [],
                  [], {}, ground_speed_factor=g)
    assert d.speed_factor_of("run2.h5") == pytest.approx(g["factors"][2]) and d.speed_factor_of("other.h5") is None
    assert "run1 0.9" in ground_speed_text(g) and "(used)" in ground_speed_text(g)

def test_a_prior_shrinks_a_factor_towards_one_by_the_posterior_of_two_normals():
    from drillrig.comparison.ground_speed import GroundSpeedFactor

    g = GroundSpeedFactor(1.10, 0.03, ()).with_prior(0.04)
    w1, w2 = 0.03 ** -2, 0.04 ** -2
    assert g.value == pytest.approx((w1 * 1.10 + w2) / (w1 + w2))
    assert g.uncertainty == pytest.approx((w1 + w2) ** -0.5)
    assert 1.0 < g.value < 1.10 and g.uncertainty < 0.03
    none = GroundSpeedFactor(float("nan"), float("nan"), ()).with_prior(0.04)
    assert none.value == 1.0 and none.uncertainty == 0.04       # no line found: the prior alone


def test_per_run_factors_with_a_prior_on_analytic_lines():
    """Lines at k_i v / L on a smooth background, a different k in each run: each recovered, and a
    weak prior moves it by less than its uncertainty."""
    from drillrig.comparison.ground_speed import estimate_ground_speed_factors

    f = np.arange(0, 50.25, 0.25)
    specs = []
    for k, v in zip(PER_RUN, SPEEDS_MPS):
        centres = [k * v / LENGTHS["furrow_spacing_along_travel"], k * v / LENGTHS["opener_packer_distance"]]
        p = 1e-2 / (1 + f**2) + sum(np.exp(-0.5 * ((f - c) / (0.06 * c)) ** 2) for c in centres)
        specs.append(Spectrum(f, {s: p for s in SIGNALS}, {}, 0.25, 0.5, "hann", 11))
    free = estimate_ground_speed_factors(SPEEDS_MPS, specs, LENGTHS)
    shrunk = estimate_ground_speed_factors(SPEEDS_MPS, specs, LENGTHS, prior_sd=0.075)
    for a, b, k in zip(free, shrunk, PER_RUN):
        assert a.value == pytest.approx(k, abs=0.005)
        assert abs(b.value - a.value) < a.uncertainty and b.prior_sd == 0.075
    with pytest.raises(Exception, match="prior_sd"):
        estimate_ground_speed_factors(SPEEDS_MPS, specs, LENGTHS, prior_sd=0.0)
