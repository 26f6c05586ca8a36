"""``drillrig compare`` (issue 5 §1): run files in, table / JSON / report out; --effect specs."""
import json

import numpy as np
import pytest

from drillrig.cli import main
from drillrig.comparison.cli import EffectSpec, parse_effect_spec
from drillrig.comparison.targets import conditions_from_run
from drillrig.runfile import RunWriter, Spectrum, open_run, write_results
from drillrig.utils.errors import ConfigError

from compare_synth import N_SEGMENTS, SIG, realisation, welch


def write_run(path, x, run_id, source="acquired"):
    meta = {"run_id": run_id, "speed_mps": 2.2, "hydraulic_pressure_kpa": 5500.0, "depth_mm": 50.0}
    with RunWriter(path, source=source, meta=meta):
        pass
    f, p = welch(x)
    write_results(path, processed={SIG: (x, {"units": "m/s^2"})},
                  processed_attrs={"t_start": 12.0, "t_end": 72.0},
                  analysis=[Spectrum(f, {SIG: p}, {SIG: "m/s^2"}, 0.25, 0.5, "hann", N_SEGMENTS, run_id)])
    return path


@pytest.mark.parametrize("spec, expected", [
    ("residue_clumps", EffectSpec("residue_clumps", {})),
    ("residue_clumps:rate_per_m=0.5,height_m=3e-2", EffectSpec("residue_clumps", {"rate_per_m": 0.5,
                                                                                 "height_m": 0.03})),
    ("coulomb_friction: force_n = 120 , enabled=true", EffectSpec("coulomb_friction", {"force_n": 120,
                                                                                       "enabled": True})),
    ("mypkg.effects:Stones", EffectSpec("mypkg.effects:Stones", {})),
    ("mypkg.effects:Stones:rate_per_m=2,kind=flint", EffectSpec("mypkg.effects:Stones", {"rate_per_m": 2,
                                                                                        "kind": "flint"})),
])
def test_effect_specs_parse_to_name_and_typed_parameters(spec, expected):
    got = parse_effect_spec(spec)
    assert got == expected
    assert [type(v) for v in got.params.values()] == [type(v) for v in expected.params.values()]


def test_an_effect_written_for_the_command_line_parses_back_to_itself():
    from drillrig.simulation.effects import effect_spec_text

    params = {"clumps_per_m": 0.329616, "mean_height_m": 0.008}
    written = effect_spec_text("residue_clumps", params, digits=6)
    assert parse_effect_spec(written) == EffectSpec("residue_clumps", params)
    assert effect_spec_text("residue_clumps", {"clumps_per_m": 0.329616}) == "residue_clumps:clumps_per_m=0.3296"
    assert effect_spec_text("coulomb_friction", {}) == "coulomb_friction"


@pytest.mark.parametrize("spec, what", [(":a=1", "no effect name"), ("x:a=1,b", "'b' is not key=value"),
                                        ("x:a=", "not key=value"), ("x:a=1,a=2", "given twice")])
def test_bad_effect_specs_say_what_is_wrong_and_the_form_expected(spec, what):
    with pytest.raises(ConfigError, match=what):
        parse_effect_spec(spec)


def test_a_known_effect_with_a_parameter_but_no_value_says_so():
    """The audit's ``residue_clumps:clumps_per_m`` read "No module named 'residue_clumps'"."""
    with pytest.raises(ConfigError, match=r"parameter 'clumps_per_m' has no value; .*residue_clumps:clumps_per_m=0\.5"):
        parse_effect_spec("residue_clumps:clumps_per_m")


def test_one_effect_given_twice_is_refused_not_applied_twice():
    from drillrig.simulation.effects import parse_effect_specs

    with pytest.raises(ConfigError, match=r"--effect residue_clumps: given twice, and an effect is applied once"):
        parse_effect_specs(["residue_clumps", "residue_clumps:clumps_per_m=0.5"])
    assert [s.name for s in parse_effect_specs(["residue_clumps", "stone_impacts"])] == ["residue_clumps",
                                                                                       "stone_impacts"]


def test_conditions_come_from_meta_and_the_steady_window(tmp_path, rng):
    run = open_run(write_run(tmp_path / "m.h5", realisation(rng), "m1"))
    c = conditions_from_run(run)
    assert (c["speed_mps"], c["pressure_kpa"], c["depth_mm"]) == (2.2, 5500.0, 50.0)
    assert c["steady_window_s"] == (12.0, 72.0) and c["duration_s"] == 60.0


def test_compare_run_files_prints_the_table_and_writes_json_report_and_plots(tmp_path, rng, capsys):
    meas = write_run(tmp_path / "meas.h5", realisation(rng), "meas")
    sims = [str(write_run(tmp_path / f"sim{i}.h5", 2 * realisation(rng), f"sim{i}", "simulated")) for i in range(3)]
    rc = main(["compare", str(meas), *sims, "--json", str(tmp_path / "c.json"), "--report", str(tmp_path / "rep"),
               "--plot", str(tmp_path / "png")])
    out = capsys.readouterr().out
    assert rc == 0
    assert "where the model fails" in out and "dB high over 0.5–15 Hz" in out
    d = json.loads((tmp_path / "c.json").read_text())
    assert d["measured"]["run_id"] == "meas" and [m["run_id"] for m in d["model"]] == ["sim0", "sim1", "sim2"]
    assert d["measured"]["meta"]["speed_mps"] == 2.2
    assert np.mean(d["per_band"][SIG]["error_db"]) == pytest.approx(20 * np.log10(2), abs=1.0)
    assert (tmp_path / "rep" / "index.html").exists() and (tmp_path / "png" / "band_errors.png").exists()


def test_compare_needs_sims_or_sim_and_a_run_with_a_spectrum_or_raw_data(tmp_path, rng, capsys):
    meas = write_run(tmp_path / "meas.h5", realisation(rng), "meas")
    assert main(["compare", str(meas)]) == 2
    assert "give either simulated run files" in capsys.readouterr().err
    with RunWriter(tmp_path / "raw.h5", source="acquired",
                   meta={"run_id": "raw", "speed_mps": 1.0, "hydraulic_pressure_kpa": 1.0, "depth_mm": 1.0}):
        pass
    assert main(["compare", str(meas), str(tmp_path / "raw.h5")]) == 2
    assert "raw.h5: neither /analysis/psd nor /raw channels" in capsys.readouterr().err


def test_sim_simulates_the_runs_conditions_over_seeds_and_compares(tmp_path, capsys):
    """A simulated run against simulations of its own conditions: same model, so only noise differs."""
    from drillrig.simulation import Conditions, simulate

    meas = simulate(Conditions(2.2, 5500.0, 50.0, 20.0, seed=99, run_id="field")).write(tmp_path / "field.h5")
    rc = main(["compare", str(meas), "--sim", "--seeds", "2", "--first-seed", "3", "--workers", "1",
               "--sim-dir", str(tmp_path / "sims"), "--signals", "ru_accel_z,sf_accel_z",
               "--json", str(tmp_path / "c.json")])
    assert rc == 0, capsys.readouterr().err
    d = json.loads((tmp_path / "c.json").read_text())
    assert [m["run_id"] for m in d["model"]] == ["field_sim_s3", "field_sim_s4"]
    sim = open_run(tmp_path / "sims" / "field_sim_s3.h5")
    assert (sim.meta["speed_mps"], sim.meta["hydraulic_pressure_kpa"], sim.meta["depth_mm"]) == (2.2, 5500.0, 50.0)
    assert sim.processed.t_end - sim.processed.t_start == pytest.approx(20.0)
    for sig in ("ru_accel_z", "sf_accel_z"):
        row = d["per_signal"][sig]
        assert abs(row["band_error_db"]) < 3 * np.hypot(row["band_error_uncertainty_db"], 0.58)
    assert "replacing" not in capsys.readouterr().out


def test_a_sim_dir_used_again_says_which_earlier_simulations_it_replaces(tmp_path, capsys):
    from drillrig.comparison.targets import simulate_conditions
    from drillrig.simulation import Conditions, simulate

    meas = simulate(Conditions(2.2, 5500.0, 25.0, 6.0, seed=99, run_id="field")).write(tmp_path / "field.h5")
    simulate_conditions(meas, [], [0], tmp_path / "sims", workers=1)
    assert "replacing" not in capsys.readouterr().out
    simulate_conditions(meas, [], [0, 1], tmp_path / "sims", workers=1)
    assert "replacing 1 simulated run(s) of an earlier comparison: field_sim_s0.h5" in capsys.readouterr().out


def test_sim_with_an_unknown_effect_names_the_known_ones(tmp_path, rng, capsys):
    meas = write_run(tmp_path / "meas.h5", realisation(rng), "meas")
    assert main(["compare", str(meas), "--sim", "--seeds", "1", "--workers", "1", "--sim-dir", str(tmp_path / "s"),
                 "--effect", "no_such_effect:rate_per_m=0.5"]) == 2
    err = capsys.readouterr().err
    assert "no_such_effect" in err and "furrow_input" in err


def test_sim_without_a_sim_dir_leaves_no_simulations_behind(tmp_path, rng, capsys, monkeypatch):
    import tempfile

    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    meas = write_run(tmp_path / "meas.h5", realisation(rng), "meas")
    assert main(["compare", str(meas), "--sim", "--seeds", "1", "--workers", "1", "--signals", "ru_accel_z"]) == 0
    assert "(removed when done; --sim-dir DIR keeps them)" in capsys.readouterr().out
    assert list(scratch.iterdir()) == []


def test_spectra_on_different_axes_are_told_apart_by_their_files(tmp_path, rng, capsys):
    x = realisation(rng)
    fine = write_run(tmp_path / "fine.h5", x, "run42")
    coarse = tmp_path / "coarse.h5"                   # a copy of the run processed at another resolution
    with RunWriter(coarse, source="simulated", meta={"run_id": "run42", "speed_mps": 2.2,
                                                     "hydraulic_pressure_kpa": 5500.0, "depth_mm": 50.0}):
        pass
    f, p = welch(x)
    write_results(coarse, processed={SIG: (x, {"units": "m/s^2"})}, processed_attrs={"t_start": 12.0, "t_end": 72.0},
                  analysis=[Spectrum(f[::2], {SIG: p[::2]}, {SIG: "m/s^2"}, 0.5, 0.5, "hann", N_SEGMENTS, "run42")])
    assert main(["compare", str(fine), str(coarse)]) == 2
    err = capsys.readouterr().err
    assert f"{coarse}: its spectrum is on another frequency axis (resolution 0.5 Hz" in err
    assert f"than {fine} (0.25 Hz" in err and "same --resolution" in err
