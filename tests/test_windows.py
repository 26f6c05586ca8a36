"""Windows-ready: no POSIX-only module imported by drillrig at import time."""
import json
from pathlib import Path

from importblock import import_all_blocked

import drillrig

# stdlib modules that exist only on POSIX systems
POSIX_ONLY = ["termios", "tty", "pty", "fcntl", "pwd", "grp", "resource", "posix", "syslog", "crypt", "nis",
              "spwd", "curses", "_posixsubprocess"]
SOURCES = sorted(Path(drillrig.__file__).parent.rglob("*.py"))


def test_every_module_imports_with_the_posix_only_modules_blocked():
    res = import_all_blocked(POSIX_ONLY, only_drillrig=True)
    assert res["failed"] == {}
    assert len(res["ok"]) == len(SOURCES) - 1        # every module but drillrig/__init__ itself (imported first)


def test_the_blocker_does_catch_a_posix_only_import(tmp_path):
    """The check above is only worth something if an import of termios by drillrig code would fail it."""
    from importblock import run_blocked

    code = "import drillrig, types, sys\nm = types.ModuleType('drillrig.fake')\nexec('import termios', m.__dict__)"
    proc = run_blocked(code, POSIX_ONLY, only_drillrig=True)
    assert proc.returncode != 0 and "No module named 'termios' (blocked by the test)" in proc.stderr
    assert run_blocked("import termios, json", POSIX_ONLY, only_drillrig=True).returncode == 0   # not drillrig's


def test_no_library_module_chooses_a_matplotlib_backend_or_loads_pyplot():
    """A notebook user keeps their backend: importing drillrig (every module) leaves matplotlib's alone."""
    from importblock import IMPORT_ALL, run_blocked

    code = IMPORT_ALL + ("import matplotlib, sys\n"
                         "print(json.dumps([matplotlib.rcParams._get_backend_or_none(), 'matplotlib.pyplot' in "
                         "sys.modules]))\n")
    proc = run_blocked(code, [], env={"MPLBACKEND": ""})
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == [None, False]
