"""coulomb_friction: dry friction in the row-unit links and cylinder seal."""
import pytest

from effect_runs import RU_LINK, RU_LINK_RATE, run, steady

LINK_T_NM = 15.0


def _cylinder_lever_m(res):
    """|dL/dtheta| of row-unit cylinder 1 by central differences of the model geometry."""
    import numpy as np

    from drillrig.simulation.model import generalized_forces

    q = res.static.q
    dq = np.zeros_like(q)
    dq[3] = 1e-6
    length = [generalized_forces(res.machine, q + s * dq, z_tb_guess=res.static.z_tb).ru_cyl_length_m[0]
              for s in (1, -1)]
    return abs(length[0] - length[1]) / 2e-6


def _std_ratios(amplitude_scale, effect):
    over = {"terrain.amplitude_scale": amplitude_scale, "terrain.furrow_rms_m": 0.0015 * amplitude_scale}
    base, fric = steady(run(1.1, overrides=over)), steady(run(1.1, [effect], overrides=over))
    return {c: fric[:, c].std() / base[:, c].std() for c in (RU_LINK, RU_LINK_RATE)}


def test_friction_slows_the_links_and_removes_relatively_more_at_small_excitation():
    """A dry-friction force of fixed size: at 1/5 of the terrain amplitude the link-rate rms
    falls to ~0.5 of the frictionless run, at full amplitude only to ~0.85 (a linear damper
    would give the same ratio at both amplitudes)."""
    eff = ("coulomb_friction", {"link_coulomb_nm": LINK_T_NM})
    full, small = _std_ratios(1.0, eff), _std_ratios(0.2, eff)
    assert full[RU_LINK_RATE] < 0.9 and full[RU_LINK] < 1.0
    assert small[RU_LINK_RATE] < full[RU_LINK_RATE] - 0.1
    assert small[RU_LINK] < full[RU_LINK]


def test_cylinder_seal_friction_acts_like_the_equivalent_joint_torque():
    """Virtual work: seal force F along the cylinder = joint torque F |dL/dtheta| (the two
    kernel laws are separate code paths; their tanh regularisations differ slightly)."""
    lever = _cylinder_lever_m(run(1.1, duration_s=0.5))
    assert 0.1 < lever < 1.0
    joint = _std_ratios(1.0, ("coulomb_friction", {"link_coulomb_nm": LINK_T_NM}))
    seal = _std_ratios(1.0, ("coulomb_friction", {"link_coulomb_nm": 0.0, "cylinder_coulomb_n": LINK_T_NM / lever}))
    for c in joint:
        assert seal[c] == pytest.approx(joint[c], abs=0.03)
