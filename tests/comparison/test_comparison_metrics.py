"""Comparison kernels (issue 5 §1): Welch statistics, bands, distances, peak matching."""
import numpy as np
import pytest
from scipy import signal

from drillrig.comparison import metrics

from compare_synth import FS_HZ, N_SEGMENTS, N, welch


def white_welch(rng, n_real):
    return np.array([welch(rng.standard_normal(N))[1] for _ in range(n_real)])


def test_welch_dof_is_welch_1967_for_hann_at_half_overlap_and_2k_without_overlap():
    for k in (1, 5, 29, 200):
        assert metrics.welch_dof(k, FS_HZ, 0.25, 0.5, "hann") == pytest.approx(36 * k**2 / (19 * k - 1), rel=1e-9)
        assert metrics.welch_dof(k, FS_HZ, 0.25, 0.0, "hann") == pytest.approx(2 * k)
    assert np.isnan(metrics.welch_dof(0, FS_HZ))


def test_db_std_and_dof_match_the_scatter_of_welch_bins_of_white_noise(rng):
    P = white_welch(rng, 30)[:, 1:-1]  # DC and Nyquist have half the dof
    nu = metrics.welch_dof(N_SEGMENTS, FS_HZ)
    level = 10 * np.log10(P)
    assert np.std(level) == pytest.approx(float(metrics.db_std(nu)), rel=0.05)
    assert float(metrics.db_std(nu)) == pytest.approx(4.34 * np.sqrt(2 / nu), rel=0.02)
    # the χ² dof itself: ν = 2 mean² / var of the bin values (true PSD of unit white noise is 2/fs)
    assert 2 * np.mean(P) ** 2 / np.var(P) == pytest.approx(nu, rel=0.08)


# a short record's estimate of white noise is far from flat, a long one's nearly
@pytest.mark.parametrize("seconds, lo, hi", [(6.0, 0.7, 0.85), (12.0, 0.85, 0.95), (60.0, 0.95, 1.0)])
def test_white_noise_flatness_is_what_welch_estimates_of_white_noise_give_short_or_long(rng, seconds, lo, hi):
    n = int(seconds * FS_HZ)
    k = (n - 400) // 200 + 1                 # segments of 4 s at half overlap (0.25 Hz at FS_HZ)
    band = (0.5, 25.0)
    got = [metrics.spectral_flatness(*signal.welch(rng.standard_normal(n), fs=FS_HZ, nperseg=400, noverlap=200),
                                     band) for _ in range(200)]
    want = metrics.white_noise_flatness(metrics.welch_dof(k, FS_HZ))
    assert np.mean(got) == pytest.approx(want, rel=0.03) and lo < want < hi
    assert metrics.white_noise_flatness(float("nan")) == 1.0


def test_chi2_interval_covers_the_true_psd_95_percent_of_the_time(rng):
    P = white_welch(rng, 30)[:, 1:-1]
    lo, hi = metrics.chi2_interval(P, metrics.welch_dof(N_SEGMENTS, FS_HZ), 0.95)
    true = 2.0 / FS_HZ
    assert np.mean((lo <= true) & (true <= hi)) == pytest.approx(0.95, abs=0.02)


def test_bin_correlation_matches_adjacent_welch_bins_of_white_noise(rng):
    r = metrics.bin_correlation(0.25, 0.25, "hann")
    assert r[:3] == pytest.approx([1.0, 4 / 9, 1 / 36], abs=1e-9)
    P = white_welch(rng, 60)[:, 2:-2]
    z = (P - P.mean()) / P.std()
    assert np.mean(z[:, 1:] * z[:, :-1]) == pytest.approx(4 / 9, abs=0.04)
    assert abs(np.mean(z[:, 2:] * z[:, :-2])) < 0.05


def test_band_edges_are_whole_numbers_inside_the_band_of_interest():
    assert metrics.band_edges((0.5, 15.0), 1.0) == [(0.5, 1.0)] + [(float(i), i + 1.0) for i in range(1, 15)]
    assert metrics.band_edges((2.0, 4.0), 0.5) == [(2.0, 2.5), (2.5, 3.0), (3.0, 3.5), (3.5, 4.0)]
    with pytest.raises(ValueError):
        metrics.band_edges((5.0, 5.0))


def test_band_weights_are_the_processing_rule_and_the_whole_axis_is_the_variance(rng):
    x = signal.lfilter(*signal.butter(2, 5.0, fs=FS_HZ), rng.standard_normal(N))
    f, p = welch(x)
    W = metrics.band_weights(f, [(0.5, 1.0), (1.0, 2.0)])
    # cells f_k ± 0.125 Hz: 0.5 and 1.0 are half in (0.5, 1.0); 1.0 and 2.0 half in (1.0, 2.0)
    assert W[0][(f >= 0.5) & (f <= 1.0)] == pytest.approx([0.5, 1.0, 0.5])
    assert W[1][(f >= 1.0) & (f <= 2.0)] == pytest.approx([0.5, 1, 1, 1, 0.5])
    assert W.sum() == pytest.approx(1.5 / 0.25)
    assert metrics.band_power(f, p, [(-np.inf, np.inf)])[0] == pytest.approx(np.var(x), rel=0.05)
    assert metrics.band_power(f, np.array([p, 2 * p]), [(0.5, 1.0), (1.0, 2.0), (2.0, 7.5)]).shape == (2, 3)


def test_band_dof_predicts_the_scatter_of_band_power(rng):
    B_RES = signal.iirpeak(3.5, 2.0, FS_HZ)
    f, _ = welch(rng.standard_normal(N))
    P = np.array([welch(signal.lfilter(*B_RES, rng.standard_normal(N)))[1] for _ in range(300)])
    bands = [(1.0, 2.0), (3.0, 4.0), (0.5, 15.0)]
    powers = metrics.band_power(f, P, bands)
    truth_like = P.mean(axis=0)  # the band dof depends on the PSD's shape, not its noise
    nu = metrics.welch_dof(N_SEGMENTS, FS_HZ)
    nu_b = metrics.band_dof(f, truth_like, bands, nu, metrics.bin_correlation(0.25, 0.25))
    assert np.std(powers, axis=0) / np.mean(powers, axis=0) == pytest.approx(np.sqrt(2 / nu_b), rel=0.12)


def test_log_spectral_distance_is_rms_of_db_difference_over_the_band():
    f = np.arange(0, 50.25, 0.25)
    meas = np.full(f.size, 1e-3)
    gain_db = np.where(f < 5.0, 3.0, -4.0)
    model = meas * 10 ** (gain_db / 10)
    in_band = (f >= 1.0) & (f < 9.0)
    n_hi, n_lo = np.sum(in_band & (f < 5)), np.sum(in_band & (f >= 5))
    expected = np.sqrt((9 * n_hi + 16 * n_lo) / (n_hi + n_lo))
    assert metrics.log_spectral_distance(f, model, meas, (1.0, 9.0)) == pytest.approx(expected, rel=1e-12)
    assert metrics.signed_error_db(4.0, 1.0) == pytest.approx(20 * np.log10(2))


def test_lsd_uncertainty_for_pure_noise_is_the_spread_of_rms_of_correlated_gaussians(rng):
    """Independent check by direct simulation of the noise model the kernel assumes."""
    K, sigma = 58, 1.2
    r = metrics.bin_correlation(0.25, 0.25)
    C = sigma**2 * np.array([[r[abs(i - j)] if abs(i - j) < r.size else 0 for j in range(K)] for i in range(K)])
    for d in (np.zeros(K), np.where(np.arange(K) < 20, 4.0, -1.0)):
        D = d + rng.multivariate_normal(np.zeros(K), C, size=4000)
        lsd = np.sqrt(np.mean(D**2, axis=1))
        predicted = np.array([metrics.lsd_uncertainty(Di, np.full(K, sigma), r) for Di in D[:100]])
        assert predicted[:, 1] == pytest.approx(sigma)  # the floor
        assert np.mean(predicted[:, 0]) == pytest.approx(np.std(lsd), rel=0.2)


def test_match_peaks_is_one_to_one_optimal_within_tolerance():
    pairs, ua, ub = metrics.match_peaks([1.0, 4.0, 7.0], [1.2, 6.4, 12.0], 0.5)
    assert pairs == [(0, 0)] and ua == [1, 2] and ub == [1, 2]
    # nearest-first would pair 1.0 with 1.1 and leave 1.2 alone; the optimum matches both
    pairs, ua, ub = metrics.match_peaks([1.0, 1.2], [1.1, 0.75], 0.3)
    assert sorted(pairs) == [(0, 1), (1, 0)] and ua == [] and ub == []
    assert metrics.match_peaks([], [3.0], 1.0) == ([], [], [0])


def test_find_psd_peaks_keeps_prominent_maxima_inside_the_band():
    f = np.arange(0, 50.25, 0.25)
    level = -40 + 10 * np.exp(-((f - 4.0) / 0.3) ** 2) + 2 * np.exp(-((f - 8.0) / 0.3) ** 2) \
        + 10 * np.exp(-((f - 20.0) / 0.3) ** 2)
    assert f[metrics.find_psd_peaks(f, level, 3.0, (0.5, 15.0))].tolist() == [4.0]


def test_merge_runs_groups_consecutive_equal_signs():
    assert metrics.merge_runs([0, 1, 1, 0, -1, -1, -1, 1]) == [(1, 3, 1), (4, 7, -1), (7, 8, 1)]
    assert metrics.merge_runs([0, 0]) == []
