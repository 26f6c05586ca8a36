"""hydraulic_compliance: a Maxwell-type hydraulic spring at the row-unit cylinders."""
import numpy as np
import pytest

from drillrig.simulation import integrator as K
from drillrig.simulation.model import generalized_forces

from effect_runs import RU_LINK, run, steady

K_HYD = 1.0e5


def _levers(res):
    """(dL_cyl/dtheta, dz_packer/dtheta) of row unit 1 by central differences of the geometry."""
    q, dq = res.static.q, np.zeros(K.NQ)
    dq[3] = 1e-6
    ev = [generalized_forces(res.machine, q + s * dq, z_tb_guess=res.static.z_tb) for s in (1, -1)]
    d_len = (ev[0].ru_cyl_length_m[0] - ev[1].ru_cyl_length_m[0]) / 2e-6
    pc = K.P_RU0 + K.RU_PC
    d_z = (ev[0].R[pc, 1] - ev[1].R[pc, 1]) / 2e-6
    return d_len, d_z


def test_link_motion_falls_as_the_series_spring_estimate_predicts():
    """Well above 1/(2 pi tau) the oil spring k resists the row unit's motion relative to the
    subframe, in parallel with nothing and against the packer tire k_t through which the
    terrain drives it: motion ratio ~ k_t / (k_t + k (dL/dz)^2).  Measured 0.53 vs 0.52."""
    base = run(2.2, duration_s=10.0)
    hyd = run(2.2, [("hydraulic_compliance", {"hydraulic_stiffness_n_per_m": K_HYD, "relaxation_s": 0.5})])
    d_len, d_z = _levers(base)
    k_tire = base.params["tires.packer.stiffness_n_per_m"]
    predicted = k_tire / (k_tire + K_HYD * (d_len / d_z) ** 2)
    measured = steady(hyd)[:, RU_LINK].std() / steady(base)[:, RU_LINK].std()
    assert measured == pytest.approx(predicted, abs=0.08)


def test_fast_relaxation_leaves_the_constant_force_cylinder():
    """With tau = 20 ms the oil leaks back within the row-unit bounce period: little is left."""
    base = steady(run(2.2))[:, RU_LINK].std()
    slow = steady(run(2.2, [("hydraulic_compliance", {"hydraulic_stiffness_n_per_m": K_HYD, "relaxation_s": 0.5})]))
    fast = steady(run(2.2, [("hydraulic_compliance", {"hydraulic_stiffness_n_per_m": K_HYD, "relaxation_s": 0.02})]))
    assert fast[:, RU_LINK].std() / base > slow[:, RU_LINK].std() / base + 0.2


def test_static_pose_is_kept_and_the_force_obeys_the_maxwell_law():
    """The spring acts on motion only: the static state is the baseline's; and integrating
    dh/dt = -k dL/dt - h/tau over the window gives  int h dt = -tau (k dL + dh)  (h = cylinder
    force - set force, read from the record; L its length)."""
    tau = 0.5
    base = run(2.2, duration_s=4.0)
    hyd = run(2.2, [("hydraulic_compliance", {"hydraulic_stiffness_n_per_m": K_HYD, "relaxation_s": tau})],
              duration_s=4.0)
    np.testing.assert_allclose(hyd.static.q, base.static.q, atol=1e-9)
    o = steady(hyd)
    h = o[:, K.O_RU_CYL_F] - steady(base)[:, K.O_RU_CYL_F].mean()       # baseline: the constant set force
    length = o[:, K.O_RU_CYL_LEN]
    lhs = h.sum() * hyd.dt_s
    rhs = -tau * (K_HYD * (length[-1] - length[0]) + (h[-1] - h[0]))
    assert abs(h).max() > 100.0                                         # the spring really acts
    assert lhs == pytest.approx(rhs, abs=0.02 * abs(h).max() * 4.0)
