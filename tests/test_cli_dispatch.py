"""The top-level command: `drillrig --help` lists every command without importing any, `drillrig CMD` imports
only CMD's module, and the listed help is the one each module registers."""
import argparse
import importlib
import json
import subprocess
import sys

import pytest

from drillrig.cli import COMMANDS, build_parser, main

HEAVY = ("numpy", "scipy", "h5py", "pandas", "matplotlib", "numba", "yaml", "importlib.metadata")


def _modules_after(argv):
    code = (f"import json, sys\nfrom drillrig.cli import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n"
            f"    pass\nprint(json.dumps(sorted(sys.modules)))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout, set(json.loads(proc.stdout.strip().splitlines()[-1]))


def test_help_lists_every_command_and_imports_none_of_them():
    out, modules = _modules_after(["--help"])
    flat = " ".join(out.split())                       # argparse wraps the help lines
    for name, (_, text) in COMMANDS.items():
        assert f"{name} {text}" in flat
    assert not modules & {m for m, _ in COMMANDS.values()}
    assert not modules & set(HEAVY), modules & set(HEAVY)


def test_a_command_imports_only_its_own_module():
    _, modules = _modules_after(["export", "--help"])
    assert "drillrig.interop.cli" in modules
    assert not modules & ({m for m, _ in COMMANDS.values()} - {"drillrig.interop.cli"})


# what `drillrig CMD --help` may not load: each costs 0.3 - 3 s of start-up (issue 11: every --help < 0.5 s)
HEAVY_FOR_HELP = ("scipy", "pandas", "matplotlib", "numba", "h5py", "dask", "distributed", "grpc", "nidaqmx",
                  "nptdms", "xarray", "pyarrow", "importlib.metadata")


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_help_loads_nothing_heavy(name):
    """Measured as what is imported, not as wall time (which depends on the machine's load)."""
    out, modules = _modules_after([name, "--help"])
    assert f"usage: drillrig {name}" in out
    assert COMMANDS[name][0] in modules
    assert not modules & set(HEAVY_FOR_HELP), sorted(modules & set(HEAVY_FOR_HELP))
    assert not any(mark in out for mark in ("``", ":mod:`", ":func:`", ":class:`")), out   # plain text, not reST


def test_the_function_named_like_its_module_stays_the_function():
    """`compare` and `calibrate` are functions exported lazily by drillrig.comparison from
    submodules of the same name: importing a submodule first does not turn the name into the module."""
    code = ("import drillrig.diagnosis.runs, drillrig.comparison.compare\n"
            "from drillrig.comparison import calibrate, compare\n"
            "from drillrig.diagnosis import diagnose, Diagnosis\n"
            "import drillrig.comparison as c\n"
            "print(all(callable(f) and not isinstance(f, type(c)) for f in (compare, diagnose, calibrate, c.compare)),"
            " Diagnosis.__module__)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "drillrig.diagnosis.runs"]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_module_registers_the_help_that_the_command_list_shows(name):
    module, text = COMMANDS[name]
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    importlib.import_module(module).register(sub)
    helps = {a.dest: a.help for a in sub._choices_actions}
    assert helps[name] == text


def test_the_full_parser_and_version(capsys):
    assert set(build_parser()._subparsers._group_actions[0].choices) == set(COMMANDS)
    with pytest.raises(SystemExit):
        main(["--version"])
    from drillrig import __version__

    assert capsys.readouterr().out.strip() == f"drillrig {__version__}"
