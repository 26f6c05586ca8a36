"""The core install (process, simulate, compare, diagnose) needs none of the extras; a command that needs
one says which (``pip install "drillrig[daq]"``), without a traceback."""
import json
import shutil

import pytest

from drillrig.utils.optional import EXTRAS, MissingDependencyError, missing_extra, optional_import

from importblock import import_all_blocked, run_blocked

EXTRA_MODULES = sorted({m for mods in EXTRAS.values() for m in mods})


def test_every_core_module_imports_with_the_extras_missing():
    res = import_all_blocked(EXTRA_MODULES)
    assert set(res["failed"]) == {"drillrig.acquisition.simdaq.server"}, res["failed"]
    assert 'pip install "drillrig[daq]"' in res["failed"]["drillrig.acquisition.simdaq.server"]
    for core in ("drillrig.processing.pipeline", "drillrig.simulation.api", "drillrig.comparison.compare",
                 "drillrig.diagnosis.runs", "drillrig.acquisition.simdaq.faults", "drillrig.cli"):
        assert core in res["ok"]


STORY = r'''
import json, sys
from drillrig.cli import main

codes = {}
codes["simulate"] = main(["simulate", "--like", "run.h5", "--duration", "8", "--seed", "1", "--out", "sim.h5"])
codes["process"] = main(["process", "run.h5"])
codes["compare"] = main(["compare", "run.h5", "sim.h5", "--signals", "ru_accel_z", "--json", "cmp.json"])
codes["acquire"] = main(["acquire", "--config", "daq_configs/plotdrill.yaml", "--simulate", "--speed", "2.2",
                         "--pressure", "5500", "--depth", "25", "--duration", "1", "--out", "acq.h5"])
codes["simdaq"] = main(["simdaq", "serve", "--port", "0"])
codes["sweep"] = main(["sweep", "sim/studies/packer_tire.yaml", "--workers", "0", "--out", "sweep"])
codes["process_many"] = main(["process", "run.h5", "sim.h5", "--workers", "2"])
print(json.dumps(codes))
'''


@pytest.mark.slow
def test_process_simulate_compare_run_without_the_extras_and_the_rest_name_their_extra(repo, tmp_path):
    shutil.copy(repo / "sample_data" / "synthetic_1p1mps.h5", tmp_path / "run.h5")
    proc = run_blocked(STORY, EXTRA_MODULES, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    codes = json.loads(proc.stdout.strip().splitlines()[-1])
    assert codes == {"simulate": 0, "process": 0, "compare": 0, "acquire": 2, "simdaq": 2, "sweep": 2,
                     "process_many": 2}, proc.stderr
    assert "ru_accel_z" in json.loads((tmp_path / "cmp.json").read_text())["per_signal"]
    err = proc.stderr
    assert "Traceback" not in err
    assert 'drillrig acquire: error: drillrig acquire needs the optional dependencies of drillrig[daq]' in err
    assert err.count('pip install "drillrig[daq]"') == 2
    assert 'drillrig sweep: error: a sweep (it writes results.parquet) needs' in err
    assert "drillrig process: error: running tasks on Dask (workers=0 runs them here) needs" in err
    assert err.count('pip install "drillrig[studies]"') == 2
    assert not (tmp_path / "sweep").exists() and not (tmp_path / "acq.h5").exists()  # refused before any work


def test_optional_import_names_the_extra_and_is_a_drillrig_error():
    assert optional_import("json", "studies", "x") is json
    with pytest.raises(MissingDependencyError, match=r'tdms_reader needs .*drillrig\[tdms\].*pip install "drillrig'
                                                     r'\[tdms\]"'):
        optional_import("nptdms_not_installed_here", "tdms", "tdms_reader")
    with pytest.raises(ValueError, match="unknown extra 'daqs'"):
        missing_extra("daqs", "x", ImportError("y"))
