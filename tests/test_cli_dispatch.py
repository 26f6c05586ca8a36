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
