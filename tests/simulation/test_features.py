"""The thesis' reported features (3.6, 4.3) and the whole field matrix without instability."""
import numpy as np
import pytest

from drillrig.simulation import simulate_many
from drillrig.simulation import test_matrix as field_matrix

from simhelpers import cached_run, psd, ru_accel

FURROW_M = 0.254 / np.sin(np.radians(45.0))
L_SEP = 0.66
RU_ONLY = (("terrain_walking_axle", False), ("terrain_tail_wheel", False))


def peak_near(f, p, f0, tol=0.5, below=None):
    """Frequency of the largest local maximum in [f0 - below, f0 + tol] (below defaults to tol)
    that stands 3 dB over its 0.5-1.5 Hz surroundings."""
    below = tol if below is None else below
    sel = np.where((f >= f0 - below) & (f <= f0 + tol))[0]
    best = None
    for i in sel:
        if p[i] >= p[i - 1] and p[i] >= p[i + 1]:
            ring = (np.abs(f - f[i]) <= 1.5) & (np.abs(f - f[i]) > 0.5)
            if 10 * np.log10(p[i] / np.median(p[ring])) > 3.0 and (best is None or p[i] > p[best]):
                best = i
    return None if best is None else f[best]


SEEDS = (7, 8)      # two terrain realisations: one 30 s record leaves the feedback peaks' levels scattered


def mean_psd(speed, switches=()):
    runs = [cached_run(speed, seed=s, switches=switches) for s in SEEDS]
    spectra = [psd(ru_accel(r), r.sample_rate_hz) for r in runs]
    return spectra[0][0], np.mean([p for _, p in spectra], axis=0)


@pytest.mark.parametrize("speed", [1.1, 2.2, 3.3])
def test_row_unit_peaks_at_furrow_and_opener_packer_pass(speed):
    f, p = mean_psd(speed)
    f_fur, f_sep = speed / FURROW_M, speed / L_SEP
    assert peak_near(f, p, f_fur) is not None, "furrow pass peak missing"
    fn, pn = mean_psd(speed, switches=(("furrow_input", False),))
    assert peak_near(fn, pn, f_sep) is not None, "opener-packer pass peak missing"
    i = np.argmin(np.abs(f - f_fur))
    assert 10 * np.log10(p[i] / pn[i]) > 3.0          # furrow off removes the furrow peak
    assert peak_near(fn, pn, f_fur, tol=0.25) is None or 10 * np.log10(p[i] / pn[i]) > 6.0


def variance_below(x, fs, f_max_hz):
    """Variance of x in 0 < f < f_max_hz, from its Welch PSD."""
    f, p = psd(x, fs)
    return p[(f > 0) & (f < f_max_hz)].sum() * (f[1] - f[0])


def test_feedback_off_lowers_row_unit_variance_substantially():
    v_base = np.var(ru_accel(cached_run(2.2)))
    v_nofb = np.var(ru_accel(cached_run(2.2, switches=(("opener_packer_feedback", False),))))
    assert 0.3 < 1 - v_nofb / v_base < 0.6             # thesis 4.3.1: about 42 % lower without feedback


def test_tail_wheel_only_input_moves_the_row_unit_under_one_percent():
    # thesis 4.3.2: variance under 11 Hz from tail-wheel inputs < 1 % of that from opener and packer inputs
    ru = cached_run(2.2, switches=RU_ONLY)
    tw = cached_run(2.2, switches=(("terrain_walking_axle", False), ("terrain_row_units", False)))
    v_ru = variance_below(ru_accel(ru), ru.sample_rate_hz, 11.0)
    v_tw = variance_below(ru_accel(tw), tw.sample_rate_hz, 11.0)
    assert 0.0 < v_tw / v_ru < 0.01


def test_soil_tool_forces_change_row_unit_variance_little():
    # thesis 4.3.1: compared with the feedback minimised and row-unit input only
    nofb_ru = (("opener_packer_feedback", False),) + RU_ONLY
    v_tool = np.var(ru_accel(cached_run(2.2, switches=nofb_ru)))
    v_notool = np.var(ru_accel(cached_run(2.2, switches=nofb_ru + (("soil_tool_forces", False),))))
    assert abs(v_notool / v_tool - 1) < 0.10            # thesis: about 2 %


def test_soil_tool_forces_off_with_feedback_stays_bounded():
    v_base = np.var(ru_accel(cached_run(3.3)))
    v_notool = np.var(ru_accel(cached_run(3.3, switches=(("soil_tool_forces", False),))))
    assert v_notool < 1.5 * v_base                      # no limit cycle without the opener's adhesion


def test_variance_rises_with_speed():
    var = [np.mean([np.var(ru_accel(cached_run(v, seed=s))) for s in SEEDS]) for v in (1.1, 2.2, 3.3, 4.4)]
    assert all(a < b for a, b in zip(var, var[1:])), var   # issue 4: rises from 1.1 to 4.4 m/s


def test_whole_field_matrix_runs_without_instability():
    res = simulate_many(field_matrix(duration_s=6.0, seed=11), workers=2)
    assert len(res) == 16
    for r in res:
        assert np.all(np.isfinite(r.out))
        proc = r.processed()
        assert all(np.all(np.isfinite(x)) for x in proc.values())
        assert np.var(proc["ru_accel_z"]) < 50.0
