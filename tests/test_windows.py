"""Windows-ready: no POSIX-only module imported by drillrig at import time, no POSIX paths, and the
parallel work (simulate_many, diagnose, a sweep on Dask) runs under the ``spawn`` start method with
``fork`` unavailable, from a script in a directory whose name has spaces."""
import ast
import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import drillrig

from importblock import import_all_blocked

# stdlib modules that exist only on POSIX systems
POSIX_ONLY = ["termios", "tty", "pty", "fcntl", "pwd", "grp", "resource", "posix", "syslog", "crypt", "nis",
              "spwd", "curses", "_posixsubprocess"]
SOURCES = sorted(Path(drillrig.__file__).parent.rglob("*.py"))


def test_every_module_imports_with_the_posix_only_modules_blocked():
    res = import_all_blocked(POSIX_ONLY, only_drillrig=True)
    assert res["failed"] == {}
    assert res["bound"] == {}                        # nor one served from sys.modules, unseen by the blocker
    assert len(res["ok"]) == len(SOURCES) - 1        # every module but drillrig/__init__ itself (imported first)


def test_the_blocker_does_catch_a_posix_only_import(tmp_path):
    """The check above is only worth something if an import of termios by drillrig code would fail it."""
    from importblock import run_blocked

    code = "import drillrig, types, sys\nm = types.ModuleType('drillrig.fake')\nexec('import termios', m.__dict__)"
    proc = run_blocked(code, POSIX_ONLY, only_drillrig=True)
    assert proc.returncode != 0 and "No module named 'termios' (blocked by the test)" in proc.stderr
    assert run_blocked("import termios, json", POSIX_ONLY, only_drillrig=True).returncode == 0   # not drillrig's
    # a module-level import of one that the standard library has loaded already (subprocess loads fcntl) is
    # served from sys.modules without asking the blocker: the scan of drillrig's namespaces finds it
    from importblock import BOUND_SCAN

    code = BOUND_SCAN + ("import drillrig, subprocess, types, json\nm = types.ModuleType('drillrig.fake')\n"
                         "sys.modules['drillrig.fake'] = m\nexec('import fcntl; from os import getpid', m.__dict__)\n"
                         "print(json.dumps(blocked_names()))")
    proc = run_blocked(code, POSIX_ONLY, only_drillrig=True)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == {"drillrig.fake": ["fcntl"]}


def test_no_library_module_chooses_a_matplotlib_backend_or_loads_pyplot():
    """A notebook user keeps their backend: importing drillrig (every module) leaves matplotlib's alone."""
    from importblock import IMPORT_ALL, run_blocked

    code = IMPORT_ALL + ("import matplotlib, sys\n"
                         "print(json.dumps([matplotlib.rcParams._get_backend_or_none(), 'matplotlib.pyplot' in "
                         "sys.modules]))\n")
    proc = run_blocked(code, [], env={"MPLBACKEND": ""})
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == [None, False]


def _constants_and_calls(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            yield "str", node.value, node.lineno
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            yield "attr", f"{node.value.id}.{node.attr}", node.lineno


def test_no_posix_device_paths_fork_calls_or_fork_start_method_in_the_package():
    bad = []
    for path in SOURCES:
        for kind, value, line in _constants_and_calls(path):
            if (kind == "str" and (value.startswith("/dev/") or value in ("fork", "forkserver"))) or \
                    (kind == "attr" and value in ("os.fork", "os.forkpty", "os.setsid", "os.killpg", "os.getuid")):
                bad.append(f"{path.relative_to(path.parents[2])}:{line}: {value}")
    assert bad == []


SPAWN_SCRIPT = r'''
"""A user's script on Windows: no fork, spawn only, the main guard."""
import json
import multiprocessing
import multiprocessing.context
import os
import sys


def no_fork(*args, **kwargs):
    raise OSError("os.fork does not exist on Windows")


if __name__ == "__main__":
    os.fork = no_fork
    for method in ("fork", "forkserver"):
        multiprocessing.context._concrete_contexts.pop(method, None)
    multiprocessing.set_start_method("spawn", force=True)
    import dask

    dask.config.set({"distributed.worker.multiprocessing-method": "spawn"})

    from drillrig.diagnosis.runs import diagnose
    from drillrig.simulation import Conditions, simulate_many
    from drillrig.studies.study import Study, run_study

    out = {}
    results = simulate_many([Conditions(2.2, 5500, 25, 5.0, 1), Conditions(3.3, 5500, 25, 5.0, 2)], workers=2)
    out["simulate_many"] = [r.conditions.speed_mps for r in results]
    out["simulate_many_rms"] = [float(r.processed()["ru_accel_z"].std()) for r in results]
    sweep = run_study(Study.load(sys.argv[1]), "sweep out", workers=2, progress=False)
    out["sweep"] = sweep.table["status"].tolist()
    from dataclasses import fields

    from drillrig.diagnosis.runs import Settings

    quick = {k: v for k, v in (("grid_points", 2), ("refine_evaluations", 0))
             if k in {f.name for f in fields(Settings)}}
    d = diagnose(sys.argv[2:], ["residue_clumps"], seeds=(1,), max_duration_s=6.0, **quick)
    out["diagnose"] = [c.effect for c in d.ranking]
    print(json.dumps(out))
'''


@pytest.mark.slow
def test_simulate_many_a_sweep_and_diagnose_run_under_spawn_without_fork(repo, tmp_path):
    work = tmp_path / "field laptop" / "my runs"
    work.mkdir(parents=True)
    (work / "user script.py").write_text(SPAWN_SCRIPT)
    (work / "study.yaml").write_text(textwrap.dedent("""\
        name: spawn_check
        conditions: {speed_mps: [2.2, 3.3], pressure_kpa: 5500, depth_mm: 25}
        duration_s: 5
        metrics: [ru_accel_variance]
        """))
    runs = []
    for name in ("run_2p2mps.h5", "run_4p4mps.h5"):
        shutil.copy(repo / "sample_data" / "hidden_a" / name, work / name)
        runs.append(name)
    proc = subprocess.run([sys.executable, "user script.py", "study.yaml", *runs], cwd=work,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["simulate_many"] == [2.2, 3.3]
    assert all(rms > 0 for rms in out["simulate_many_rms"])
    assert out["sweep"] == ["ok", "ok"]
    assert out["diagnose"] == ["residue_clumps"]
    assert (work / "sweep out" / "results.csv").exists()
