"""The thesis' reported features (3.6, 4.3) and the whole field matrix without instability."""
import numpy as np
import pytest

from drillrig.simulation import simulate_many
from drillrig.simulation import test_matrix as field_matrix

from conftest import cached_run, psd, ru_accel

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


@pytest.mark.parametrize("speed", [1.1, 2.2, 3.3])
def test_row_unit_peaks_at_furrow_and_opener_packer_pass(speed):
    base = cached_run(speed)
    f, p = psd(ru_accel(base), base.sample_rate_hz)
    f_fur, f_sep = speed / FURROW_M, speed / L_SEP
    assert peak_near(f, p, f_fur) is not None, "furrow pass peak missing"
    nofur = cached_run(speed, switches=(("furrow_input", False),))
    fn, pn = psd(ru_accel(nofur), nofur.sample_rate_hz)
    # at 3.3 m/s the feedback peak is pulled down toward the row-unit bounce (~4 Hz), as in the
    # thesis (simulated 4.0 Hz against a 5.0 Hz pass frequency, 3.6.1)
    below = 1.25 if speed > 3.0 else 0.5
    assert peak_near(fn, pn, f_sep, below=below) is not None, "opener-packer pass peak missing"
    i = np.argmin(np.abs(f - f_fur))
    assert 10 * np.log10(p[i] / pn[i]) > 3.0          # furrow off removes the furrow peak
    assert peak_near(fn, pn, f_fur, tol=0.25) is None or 10 * np.log10(p[i] / pn[i]) > 6.0


def test_feedback_soil_tool_and_single_inputs():
    v_base = np.var(ru_accel(cached_run(2.2)))
    v_nofb = np.var(ru_accel(cached_run(2.2, switches=(("opener_packer_feedback", False),))))
    assert 0.15 < 1 - v_nofb / v_base < 0.7            # thesis: about 42 % lower without feedback
    v_ru = np.var(ru_accel(cached_run(2.2, switches=RU_ONLY)))
    v_tw = np.var(ru_accel(cached_run(2.2, switches=(("terrain_walking_axle", False), ("terrain_row_units", False)))))
    assert v_tw / v_ru < 0.05                           # thesis: under 1 %


@pytest.mark.xfail(strict=True, reason="known gap: the opener's side-adhesion damping dominates the row unit's "
                   "damping here, so removing soil-tool forces raises the variance ~2.3x (thesis: ~2 %)")
def test_soil_tool_forces_change_row_unit_variance_little():
    # thesis 4.3.1: compared with the feedback minimised and row-unit input only
    nofb_ru = (("opener_packer_feedback", False),) + RU_ONLY
    v_tool = np.var(ru_accel(cached_run(2.2, switches=nofb_ru)))
    v_notool = np.var(ru_accel(cached_run(2.2, switches=nofb_ru + (("soil_tool_forces", False),))))
    assert abs(v_notool / v_tool - 1) < 0.15            # thesis: about 2 %


def test_variance_rises_with_speed():
    var = [np.var(ru_accel(cached_run(v))) for v in (1.1, 2.2, 3.3, 4.4)]
    assert var[0] < var[1] < var[2]                     # rises 1.1 -> 3.3 m/s
    assert var[3] > var[1] > 3 * var[0]                 # 4.4 m/s above 2.2 (near 3.3: the rise flattens here)


def test_whole_field_matrix_runs_without_instability():
    res = simulate_many(field_matrix(duration_s=6.0, seed=11), n_jobs=2)
    assert len(res) == 16
    for r in res:
        assert np.all(np.isfinite(r.out))
        proc = r.processed()
        assert all(np.all(np.isfinite(x)) for x in proc.values())
        assert np.var(proc["ru_accel_z"]) < 50.0
