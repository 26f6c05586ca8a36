"""The simulated run file: schema, /processed, /truth, /analysis by the processing code; the CLI."""
import numpy as np

from drillrig.cli import main
from drillrig.runfile import open_run
from drillrig.signals import CANONICAL_SIGNALS


def test_cli_writes_a_valid_simulated_run(tmp_path):
    out = tmp_path / "sim.h5"
    rc = main(["simulate", "--speed", "2.2", "--pressure", "5500", "--depth", "25", "--duration", "6", "--seed", "1",
               "--out", str(out), "--switch", "furrow_input=off", "--set", "terrain.furrow_rms_m=0.002"])
    assert rc == 0
    run = open_run(out)
    assert run.source == "simulated" and run.meta["speed_mps"] == 2.2
    p = run.processed
    assert set(CANONICAL_SIGNALS) <= set(p.signals) and p.sample_rate_hz == 100
    assert p.t_end - p.t_start == 6.0 and len(p.signals["ru_accel_z"]) == 600
    assert all(np.all(np.isfinite(v)) for v in p.signals.values())
    assert p.signal_attrs["ru_accel_z"]["frame"] == "earth"
    truth = run.truth()
    assert "opener_1" in truth.terrain_m and truth.opener_depth_m.shape == (3, truth.time_s.size)
    assert set(np.unique(truth.contact_state)) <= {0, 1}
    assert "furrow_input" in [e["name"] for e in truth.effects] and "furrow_rms_m" in truth.parameter_set
    assert {"psd", "variance"} <= set(run.analysis_kinds)
    like = tmp_path / "like.h5"
    assert main(["simulate", "--like", str(out), "--out", str(like), "--no-analysis"]) == 0
    assert open_run(like).processed.t_end - open_run(like).processed.t_start == 6.0


def test_sensor_level_outputs_include_gravity():
    from drillrig.simulation import Conditions, simulate

    res = simulate(Conditions(1.1, 5500, 25, 2, 0))
    s = res.sensor_signals()
    assert abs(np.mean(s["ru1_accel_fz"][0]) - 9.81) < 0.05 and s["pw_force"][0].mean() < 0
    assert s["boom_imu_fz"][0].size == res.t_s.size


def test_cli_effect_given_by_import_path_with_parameters(tmp_path):
    """`--effect module:Class:k=v` reaches the simulation with its parameters (recorded in /truth)."""
    from drillrig.cli import main
    from drillrig.runfile import open_run

    out = tmp_path / "fx.h5"
    assert main(["simulate", "--speed", "2.2", "--pressure", "5500", "--depth", "25", "--duration", "3",
                 "--no-analysis", "--effect", "drillrig.effects.residue_clumps:ResidueClumps:clumps_per_m=0.7",
                 "--out", str(out)]) == 0
    applied = [e for e in open_run(out).truth().effects if e["kind"] == "effect"]
    assert applied[0]["params"]["clumps_per_m"] == 0.7
