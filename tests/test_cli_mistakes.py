"""Every command, fed a user's mistakes, answers with one clear line and a non-zero exit code — never a traceback.

The walk runs :func:`drillrig.cli.main` in-process (one import for all cases); the cases
that depend on the process itself (no NI-DAQmx driver, a closed pipe, an unexpected
exception) run it as a user does.
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import warnings

import h5py
import numpy as np
import pytest
from clihelpers import drillrig_cli

from drillrig.cli import EXIT_INTERNAL, main
from drillrig.runfile import RunWriter
from drillrig.utils.resources import packaged

SAMPLE = "synthetic_1p1mps.h5"
META = ["--speed", "2.2", "--pressure", "5500", "--depth", "25"]


def _sha(path) -> str:
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


@pytest.fixture(scope="module")
def files(repo, tmp_path_factory):
    """A good raw run, malformed copies of it, and other things a user may pass by mistake."""
    d = tmp_path_factory.mktemp("walk")
    good = d / "good.h5"
    shutil.copy(repo / "sample_data" / SAMPLE, good)

    def variant(name, change):
        path = d / name
        shutil.copy(good, path)
        with h5py.File(path, "r+") as f:
            change(f)
        return path

    def strings(f):
        n, attrs = f["raw/p_ru"].shape[0], dict(f["raw/p_ru"].attrs)
        del f["raw/p_ru"]
        f["raw"].create_dataset("p_ru", data=np.array([b"x"] * n)).attrs.update(attrs)

    out = {
        "good": good,
        "strings": variant("strings.h5", strings),
        "speed_fast": variant("speed_fast.h5", lambda f: f["meta"].attrs.__setitem__("speed_mps", "fast")),
        "speed_negative": variant("speed_neg.h5", lambda f: f["meta"].attrs.__setitem__("speed_mps", -2.2)),
        "speed_nan": variant("speed_nan.h5", lambda f: f["meta"].attrs.__setitem__("speed_mps", np.nan)),
        "pressure_mpa_as_kpa": variant("pressure.h5",
                                       lambda f: f["meta"].attrs.__setitem__("hydraulic_pressure_kpa", 5.5e7)),
        "rate_2k": variant("rate_2k.h5", lambda f: f["raw/p_ru"].attrs.__setitem__("sample_rate_hz", "2k")),
        "unequal": variant("unequal.h5", lambda f: f["raw/p_ru"].resize((f["raw/p_ru"].shape[0] - 500,))),
        "out_of_range": variant("out_of_range.h5", lambda f: f["raw/ru_accel_z"].__setitem__(slice(100, 110), 4.9)),
        "text": d / "text.h5",
        "other_hdf5": d / "other.h5",
        "dangling": d / "dangling.h5",
        "a_file": d / "a_file",
        "bad_config": d / "bad_config.yaml",
        "bad_study": d / "bad_study.yaml",
        "dir": d,
    }
    out["simulated"] = d / "simulated.h5"          # a simulated run holds no /raw
    with RunWriter(out["simulated"], source="simulated",
                   meta={"run_id": "sim", "speed_mps": 2.2, "hydraulic_pressure_kpa": 5500.0, "depth_mm": 25.0}):
        pass
    from drillrig.simulation import Conditions, simulate

    out["no_analysis"] = simulate(Conditions(2.2, 5500, 25, 1.0, 1)).write(d / "no_analysis.h5", analyse=False)
    out["text"].write_text("not an HDF5 file")
    out["empty_tdms"], out["text_tdms"] = d / "empty.tdms", d / "text.tdms"
    out["empty_tdms"].write_bytes(b"")
    out["text_tdms"].write_text("not tdms\n")
    with h5py.File(out["other_hdf5"], "w") as f:
        f["x"] = [1, 2]
    os.symlink(d / "nowhere.h5", out["dangling"])
    out["a_file"].write_text("")
    cfg = (packaged("daq_configs/plotdrill.yaml")).read_text()
    out["bad_config"].write_text(cfg.replace("sample_rate_hz: 2000", "sampel_rate: 2000"))
    out["bad_study"].write_text("name: x\nconditions: {speed_mps: [2.2], pressur_kpa: [5500], depth_mm: [25]}\n")
    return out


def _cases(f, repo):
    cfg = str(packaged("daq_configs/plotdrill.yaml"))
    acq = ["acquire", "--config", cfg, "--simulate", "--fast", "--scenario", "tones", "--duration", "1"]
    new = str(f["dir"] / "new.h5")
    imp = ["--config", cfg]
    return {
        # process: files that are not runs, and runs with malformed content
        "process missing file": (["process", str(f["dir"] / "missing.h5")], "missing.h5: no such file"),
        "process text file": (["process", str(f["text"])], "cannot be read as HDF5"),
        "process other HDF5": (["process", str(f["other_hdf5"])], "not a drillrig run"),
        "process raw strings": (["process", str(f["strings"])], r"/raw/p_ru: expected a 1-D dataset of numbers"),
        "process speed 'fast'": (["process", str(f["speed_fast"])],
                                 "attr speed_mps: expected a number in m/s, got 'fast'"),
        "process speed -2.2": (["process", str(f["speed_negative"])],
                               r"speed_mps: expected a number in \[0.05, 10.0\] m/s"),
        "process speed NaN": (["process", str(f["speed_nan"])], "speed_mps: expected a finite number, got nan"),
        "process pressure in Pa": (["process", str(f["pressure_mpa_as_kpa"])],
                                   r"hydraulic_pressure_kpa: expected a number in \[0.0, 25000.0\] kPa"),
        "process rate '2k'": (["process", str(f["rate_2k"])], "attr sample_rate_hz: expected a number in Hz, got '2k'"),
        "process unequal channels": (["process", str(f["unequal"])], "raw channels have unequal lengths"),
        "process out of range": (["process", str(f["out_of_range"])],
                                 r"10 of \d+ raw samples outside the valid range.*\(value 4\.9\).*--allow-out"),
        "process window outside": (["process", str(f["good"]), "--window", "500:600"], "lies outside the record"),
        "process window before zero": (["process", str(f["good"]), "--window", "-5:3"],
                                       "steady window -5:3 s lies outside the record"),   # not "expected one argument"
        "process stationary outside": (["process", str(f["good"]), "--stationary", "500:600"],
                                       "stationary period 500:600 s lies outside the record.*--stationary T0:T1"),
        "process stationary too short": (["process", str(f["good"]), "--stationary", "1:1.5"],
                                         "0.5 s long, shorter than 1 s"),
        "process resolution 0": (["process", str(f["good"]), "--resolution", "0"], "resolution_hz"),
        "process workers -1": (["process", str(f["good"]), str(f["good"]), "--workers", "-1"], "--workers"),
        # export
        "export --raw of a simulated run": (["export", str(f["simulated"]), "--to", "netcdf", "--raw"],
                                            "has no /raw channels to export.*without --raw"),
        # import
        "import speed -3": (["import", str(f["empty_tdms"]), *imp, "--speed", "-3", *META[2:], "--out", new],
                            r"--speed: expected a number in \[0.05"),
        "import empty file": (["import", str(f["empty_tdms"]), *imp, *META, "--out", new], "the file is empty"),
        "import text file": (["import", str(f["text_tdms"]), *imp, *META, "--out", new],
                             "not a readable TDMS file"),
        # simulate
        "simulate no conditions": (["simulate", "--out", new], "give --speed, --pressure, --depth"),
        "simulate speed -1": (["simulate", *META[2:], "--speed", "-1", "--out", new], "speed_mps"),
        "simulate speed 'fast'": (["simulate", "--speed", "fast", *META[2:], "--out", new], "--speed"),
        "simulate like malformed": (["simulate", "--like", str(f["speed_fast"]), "--out", new], "speed_mps"),
        "simulate unknown parameter": (["simulate", *META, "--set", "tires.packer.raduis_m=0.3", "--out", new],
                                       "did you mean 'tires.packer.radius_m'"),
        "simulate unknown effect": (["simulate", *META, "--effect", "nosuch", "--out", new], "known effects"),
        "simulate out in no dir": (["simulate", *META, "--out", str(f["dir"] / "nodir" / "x.h5")], "does not exist"),
        "simulate out dangling link": (["simulate", *META, "--out", str(f["dangling"])], "is a symbolic link"),
        "simulate out exists": (["simulate", *META, "--out", str(f["good"])], "exists already"),
        "simulate seed -1": (["simulate", *META, "--seed", "-1", "--out", new], r"--seed: expected an integer in \[0"),
        "simulate effect not an Effect": (["simulate", *META, "--effect", "os:path", "--out", new],
                                          "'os:path' names .*, not an effect"),
        "simulate row unit mass 0": (["simulate", *META, "--set", "masses.row_unit_kg=0", "--out", new],
                                     r"masses.row_unit_kg: expected a number in \(0.0"),
        "simulate inertia 0": (["simulate", *META, "--set", "masses.row_unit_inertia_kgm2=0", "--out", new],
                               r"masses.row_unit_inertia_kgm2: expected a number in \(0.0"),
        "simulate boom mass 0": (["simulate", *META, "--set", "masses.boom_kg=0", "--out", new], "masses.boom_kg"),
        "simulate pressure 15000": (["simulate", *META[:2], "--pressure", "15000", *META[4:], "--out", new],
                                    "15000 kPa is beyond what the model holds at 25 mm depth.*holds up to about"),
        "simulate pressure 25000": (["simulate", *META[:2], "--pressure", "25000", *META[4:], "--out", new],
                                    "25000 kPa is beyond what the model holds.*Lower the pressure"),
        "simulate duration 0.5": (["simulate", *META, "--duration", "0.5", "--out", new],
                                  r"--duration: expected a number in \[4.0, 3600.0\] s.*Welch segment"),
        "simulate fieldlike no analysis": (["simulate", *META, "--fieldlike", "--no-analysis", "--out", new],
                                           "not allowed with argument"),
        "process no-analysis run": (["process", str(f["no_analysis"])], "simulated with --no-analysis.*again without"),
        "compare no-analysis run": (["compare", str(f["no_analysis"]), str(f["no_analysis"])],
                                    "simulated with --no-analysis.*again without"),
        # acquire
        "acquire config typo": ([*acq[:2], str(f["bad_config"]), *acq[3:], *META, "--out", new],
                                "did you mean 'sample_rate_hz'"),
        "acquire out in no dir": ([*acq, *META, "--out", str(f["dir"] / "nodir" / "x.h5")], "does not exist"),
        "acquire out dangling link": ([*acq, *META, "--out", str(f["dangling"])], "is a symbolic link"),
        "acquire speed -2": ([*acq, "--speed", "-2", *META[2:], "--out", new], r"--speed: expected a number in \[0.05"),
        "acquire duration -1": ([*acq[:-1], "-1", *META, "--out", new], "--duration"),
        "acquire bad fault": ([*acq, *META, "--fault", "bogus", "--out", new], "expected KIND"),
        "acquire flush interval 5": ([*acq, *META, "--flush-interval", "5", "--out", new], "flush_interval_s"),
        "acquire unknown scenario": ([*acq, *META, "--scenario", "nosuch", "--out", new], "scenario 'nosuch'"),
        "simdaq unknown scenario": (["simdaq", "serve", "--config", cfg, "--scenario", "nosuch"], "scenario 'nosuch'"),
        # a run file given where a YAML file belongs
        "acquire config a run": ([*acq[:2], str(f["good"]), *acq[3:], *META, "--out", new],
                                 r"good\.h5: is an HDF5 file \(a run file\?\), not a DAQ config \(YAML text\)"),
        "simulate params a run": (["simulate", *META, "--params", str(f["good"]), "--out", new],
                                  r"good\.h5: is an HDF5 file .*not a parameter set"),
        "sweep a run": (["sweep", str(f["good"])], r"good\.h5: is an HDF5 file .*not a study"),
        "sweep out onto a file": (["sweep", "sim/studies/quick_look.yaml", "--out", str(f["a_file"]), "--workers", "0"],
                                  r"--out .*a_file: is a file, and --out names a folder to write the study's results"),
        "compare reference a run": (["compare", "--reference", str(f["good"])], r"good\.h5: is an HDF5 file .*not a "
                                                                                r"reference"),
        # compare, diagnose, sweep, report
        "compare missing sim": (["compare", str(f["good"]), str(f["dir"] / "missing.h5")],
                                "no such file|run `drillrig process"),
        "compare band reversed": (["compare", str(f["good"]), str(f["good"]), "--band", "15", "0.5"],
                                  "expected LO < HI"),
        "compare seeds 0": (["compare", str(f["good"]), "--sim", "--seeds", "0"], "--seeds"),
        "compare malformed run": (["compare", str(f["speed_fast"]), str(f["good"])], "speed_mps"),
        "compare signals all and more": (["compare", str(f["good"]), str(f["good"]), "--signals", "ru_accel_z", "all"],
                                         "'all' stands alone"),
        "compare seeds without sim": (["compare", str(f["good"]), str(f["good"]), "--seeds", "3"],
                                      "--seeds only applies with --sim"),
        "compare band above nyquist": (["compare", str(f["good"]), str(f["good"]), "--band", "60", "100"],
                                       "60–100 Hz is not within the spectra's axis, 0–50 Hz"),
        "diagnose unknown effect": (["diagnose", str(f["good"]), "--effects", "nosuch"], "known effects"),
        "diagnose grid 0": (["diagnose", str(f["good"]), "--grid", "0"], "--grid"),
        "diagnose plan 3": (["diagnose", str(f["good"]), "--plan", "3"], "--plan"),
        "diagnose plan a reference": (["diagnose", "--reference", "thesis", "--plan"], "--plan goes with run files"),
        "diagnose text file": (["diagnose", str(f["text"])], "cannot be read as HDF5"),
        "sweep missing study": (["sweep", str(f["dir"] / "missing.yaml")], "missing.yaml"),
        "sweep study typo": (["sweep", str(f["bad_study"])], "did you mean 'pressure_kpa'"),
        "sweep workers -1": (["sweep", str(f["bad_study"]), "--workers", "-1"], "--workers"),
        "compare json onto a run": (["compare", str(f["good"]), str(f["good"]), "--json", str(f["good"])],
                                    r"--json .*good\.h5: is an HDF5 file \(a run file\?\).*e\.g\. .*good\.json"),
        "calibrate out onto a run": (["calibrate", str(f["good"]), "--out", str(f["good"])],
                                     r"--out .*good\.h5: is an HDF5 file.*e\.g\. .*good\.yaml"),
        "diagnose json onto a run": (["diagnose", str(f["good"]), "--json", str(f["good"])],
                                     r"--json .*good\.h5: is an HDF5 file"),
        "compare json onto a folder": (["compare", str(f["good"]), str(f["good"]), "--json", str(f["dir"])],
                                       r"--json .*: is a folder; give a file name such as .*out\.json"),
        "report missing run": (["report", str(f["dir"] / "missing.h5")], "no such file"),
        "report out onto a file": (["report", str(f["good"]), "--out", str(f["a_file"])],
                                   "a_file: is a file, and a report is a folder"),
        "process plot onto a file": (["process", str(f["good"]), "--plot", str(f["a_file"])],
                                     r"--plot .*a_file: is a file, and --plot names a folder"),
        "compare report onto a file": (["compare", str(f["good"]), str(f["good"]), "--report", str(f["a_file"])],
                                       r"--report .*a_file: is a file"),
    }


def test_every_command_answers_a_mistake_with_one_clear_line_and_leaves_the_files_alone(files, repo, capsys,
                                                                                       monkeypatch):
    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)   # main() routes warnings to lines
    hashes = {k: _sha(v) for k, v in files.items() if k != "dir" and v.is_file() and not v.is_symlink()}
    failures = []
    for name, (argv, expected) in _cases(files, repo).items():
        try:
            rc = main(argv)
        except SystemExit as e:            # argparse: usage line and error, exit 2
            rc = e.code
        out = capsys.readouterr()
        text = out.out + out.err
        if rc in (0, None) or "Traceback" in text or "internal error" in text or not re.search(expected, text):
            failures.append(f"{name}: exit {rc}, expected /{expected}/ in:\n{text[-600:]}")
    assert not failures, "\n\n".join(failures)
    # nothing was written: raw data and earlier results unchanged, no stray outputs
    assert {k: _sha(files[k]) for k in hashes} == hashes
    assert not (files["dir"] / "new.h5").exists()


def _drillrig(*args, env=None, **kw):
    return drillrig_cli(*args, timeout=120, env=env or {}, **kw)


def test_acquire_without_the_ni_daqmx_driver_says_what_to_do(repo, tmp_path):
    p = _drillrig("acquire", "--config", str(packaged("daq_configs/plotdrill.yaml")), "--duration", "1", *META,
                  "--out", str(tmp_path / "r.h5"), stdin=subprocess.DEVNULL)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "NI-DAQmx is not installed" in p.stderr and "--simulate" in p.stderr and "--simdaq HOST:PORT" in p.stderr
    assert not (tmp_path / "r.h5").exists()


def test_an_unexpected_error_is_one_line_and_its_traceback_is_shown_on_request(monkeypatch, capsys):
    import drillrig.processing.cli as pcli

    def broken(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(pcli, "run", broken)
    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)
    monkeypatch.delenv("DRILLRIG_DEBUG", raising=False)
    assert main(["process", "x.h5"]) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "internal error: ZeroDivisionError: a bug" in err and "--debug" in err and "Traceback" not in err
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "process", "x.h5"])
    monkeypatch.setenv("DRILLRIG_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        main(["process", "x.h5"])


def test_output_cut_short_by_the_reader_ends_quietly(repo, tmp_path):
    run = tmp_path / "r.h5"
    shutil.copy(repo / "sample_data" / SAMPLE, run)
    p = subprocess.Popen([sys.executable, "-m", "drillrig.cli", "process", str(run)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.stdout.readline()
    p.stdout.close()                                 # `drillrig process r.h5 | head -1`
    err = p.stderr.read().decode()
    p.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err
