"""opener_soil_damping: velocity-related soil resistance on the buried opener, more at depth."""
import math

import numpy as np
import pytest

from drillrig.effects.opener_soil_damping import link_damping_nms_per_rad
from drillrig.simulation import Conditions, Parameters, simulate
from drillrig.simulation import integrator as K

from effect_runs import RU_LINK_RATE, steady

P = Parameters.load()


def test_the_link_damping_grows_by_the_buried_side_area_times_the_lever_squared():
    res = simulate(Conditions(2.2, 5500, 50, 0.5, 1), effects=[("opener_soil_damping",
                                                               {"side_viscosity_ns_per_m3": 1e5})])
    c_z = 1e5 * 2 * P["tool.side_length_m"] * 0.050                        # N s/m on the opener
    lever = P["geometry.ru_link_length_m"] * math.cos(P["geometry.ru_link_angle_rad"])
    expected = P["row_unit.link_viscous_nms_per_rad"] + c_z * lever ** 2
    laws = res.inputs.force_laws(res.machine.laws)
    assert laws.link_viscous_nms_per_rad == pytest.approx(expected)
    assert link_damping_nms_per_rad(1e5, 25.0, 0.15, 0.4, 0.0) == pytest.approx(1e5 * 2 * 0.15 * 0.025 * 0.16)


def test_the_lever_is_the_openers_vertical_motion_per_link_rotation():
    """The model's own kinematics: the opener's vertical velocity is linear in the generalised
    velocities; its coefficient on the link rate, regressed over a run, is L cos(theta) (the
    parallel linkage translates the row unit)."""
    o = steady(simulate(Conditions(2.2, 5500, 25, 4.0, 1)))
    z_dot = np.gradient(o[:, K.O_DOP], 0.0025)
    rates = o[:, K.O_QD:K.O_QD + K.NQ]
    coef = np.linalg.lstsq(rates, z_dot, rcond=None)[0]
    lever = P["geometry.ru_link_length_m"] * math.cos(P["geometry.ru_link_angle_rad"])
    assert abs(coef[RU_LINK_RATE - K.O_QD]) == pytest.approx(lever, rel=0.1)


def test_it_damps_the_row_unit_more_at_the_deeper_setting():
    eff = [("opener_soil_damping", {"side_viscosity_ns_per_m3": 1e5})]
    drop = {}
    for d in (25.0, 50.0):
        base = steady(simulate(Conditions(3.3, 5500, d, 8.0, 2)))[:, K.O_A_RU + 1].var()
        damped = steady(simulate(Conditions(3.3, 5500, d, 8.0, 2), effects=eff))[:, K.O_A_RU + 1].var()
        drop[d] = damped / base
    assert drop[50.0] < drop[25.0] < 1.0


@pytest.mark.parametrize("c", [0.0, 3.0e5])
def test_stable_over_its_range(c):
    res = simulate(Conditions(4.4, 8275, 50, 2.0, 3), effects=[("opener_soil_damping",
                                                               {"side_viscosity_ns_per_m3": c})])
    assert np.isfinite(res.out).all()
