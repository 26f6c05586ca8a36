"""residue_clumps: Poisson clumps on the packer tracks raise broadband row-unit power, more
at higher speed, by the amount the added packer-track height predicts."""
import numpy as np
import pytest
from scipy.signal import welch

from drillrig.effects.residue_clumps import GAMMA_SHAPE
from drillrig.simulation import integrator as K
from drillrig.simulation.effects import get_effect

from effect_runs import FS_HZ, RU_ACCEL_Z, run, steady


def test_added_height_obeys_campbells_theorem(long_inputs):
    """Shot noise of raised-cosine bumps: mean rate E[h] E[L]/2, variance rate E[h^2] E[L] 3/8."""
    inputs = long_inputs()
    eff = get_effect("residue_clumps")
    p = eff.resolve({"clumps_per_m": 1.0, "mean_height_m": 0.01, "mean_length_m": 0.3})
    eff.apply(inputs, p, None, np.random.default_rng(5))
    eh2 = (1 + 1 / GAMMA_SHAPE) * 0.01 ** 2
    for k in (1, 2, 3):
        dz = inputs.extra_height[f"packer_{k}"][inputs.taper[f"opener_{k}"] >= 1]
        assert dz.mean() == pytest.approx(1.0 * 0.01 * 0.3 / 2, rel=0.08)
        assert dz.var() == pytest.approx(1.0 * eh2 * 0.3 * 3 / 8, rel=0.15)
    assert not inputs.extra_height["opener_1"].any() and not inputs.extra_height["walking_axle"].any()
    # independent per row unit
    assert abs(np.corrcoef(inputs.extra_height["packer_1"], inputs.extra_height["packer_2"])[0, 1]) < 0.05


def test_quasi_static_response_follows_the_added_packer_height():
    """Well below the row-unit bounce (~4 Hz) the packer rides its terrain, so the clump-driven
    acceleration (difference of two runs on one seed) has PSD (2 pi f)^4 S_h(f) |H_fb|^2,
    S_h the added height met by the packer in time and H_fb = 1 / (1 - C_fb e^{-i 2 pi f L_sep / v})
    the opener-packer feedback of Eq. 3.3 (C_fb = 0.55, L_sep = 0.66 m)."""
    v, eff = 1.1, [("residue_clumps", {"clumps_per_m": 1.0, "mean_height_m": 0.01})]
    base, clumps = run(v, duration_s=20.0), run(v, eff, duration_s=20.0)
    o = steady(clumps)
    d = o[:, RU_ACCEL_Z] - steady(base)[:, RU_ACCEL_Z]
    x_packer = clumps.machine.design["packer_1"][0] + o[:, K.O_XBOOM]
    h = np.interp(x_packer, clumps.inputs.x_m, clumps.inputs.extra_height["packer_1"])
    f, p_d = welch(d, fs=FS_HZ, nperseg=2048)
    _, p_h = welch(h, fs=FS_HZ, nperseg=2048)
    h_fb = 1.0 / np.abs(1.0 - 0.55 * np.exp(-2j * np.pi * f * 0.66 / v)) ** 2
    sel = (f >= 0.3) & (f <= 1.0)         # measured ~0.9 here; ~0.5 at 1-2 Hz, nearer the bounce
    ratio = p_d[sel].sum() / ((2 * np.pi * f[sel]) ** 4 * p_h[sel] * h_fb[sel]).sum()
    assert 0.65 < ratio < 1.35


def test_raises_broadband_row_unit_power_more_at_higher_speed():
    eff = [("residue_clumps", {"clumps_per_m": 0.5, "mean_height_m": 0.01})]
    gain = {}
    for v in (1.1, 2.2):   # (at 3.3 m/s 10 mm clumps start the packer bouncing: the Eq. 3.3 loop's limit)
        a0 = steady(run(v))[:, RU_ACCEL_Z]
        a1 = steady(run(v, eff))[:, RU_ACCEL_Z]
        f, p0 = welch(a0, fs=FS_HZ, nperseg=1024)
        _, p1 = welch(a1, fs=FS_HZ, nperseg=1024)
        bands = [(f >= lo) & (f < hi) for lo, hi in ((0.5, 3), (3, 6), (6, 10), (10, 20))]
        ratios = [p1[b].sum() / p0[b].sum() for b in bands]
        assert min(ratios) > 1.0, (v, ratios)          # broadband: every band rises
        gain[v] = a1.var() / a0.var()
    assert gain[2.2] > gain[1.1] + 0.2 and gain[1.1] > 1.1     # measured 1.7 and 1.24
