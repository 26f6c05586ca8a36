"""The command line: each command is registered once, by the module listed for it."""
import argparse
import importlib

import pytest

from drillrig.cli import COMMANDS, build_parser

MODULES: dict[str, set[str]] = {}
for _command, (_module, _) in COMMANDS.items():
    MODULES.setdefault(_module, set()).add(_command)


@pytest.mark.parametrize("module, commands", sorted(MODULES.items()))
def test_each_module_registers_exactly_the_commands_listed_for_it(module, commands):
    sub = argparse.ArgumentParser(prog="drillrig").add_subparsers()
    importlib.import_module(module).register(sub)
    assert set(sub.choices) == commands


def test_the_full_parser_registers_every_command_once():
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert sorted(a.dest for a in sub._choices_actions) == sorted(COMMANDS)
