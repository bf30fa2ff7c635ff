"""Every option of every EBTS command has help text, and its --help says its default."""

from __future__ import annotations

import argparse
import importlib

import pytest

from ebts_ga.cli import HelpFormatter

PARSERS = [
    ('ebts_ga.bag_tools.cli', 'build_parser'),
    ('ebts_ga.tools.table_cli', 'build_parser'),
    ('ebts_ga.tools.report_cli', 'parser'),
    ('ebts_ga.tools.experiment_cli', 'parser'),
    ('ebts_sim.tools.deploy_cli', 'build_parser'),
    ('ebts_sim.tools.evolve_cli', 'build_parser'),
    ('ebts_sim.tools.render_cli', 'build_parser'),
    ('ebts_sim.tools.replay_cli', 'build_parser'),
    ('ebts_ga.tools.ros2_fallback', 'build_parser'),
]


def options(parser: argparse.ArgumentParser, name: str):
    """(command, parser, option) of a parser and of its verbs'."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for verb, sub in action.choices.items():
                yield from options(sub, f'{name} {verb}')
        elif action.option_strings and not isinstance(action, argparse._HelpAction):
            yield name, parser, action


@pytest.mark.parametrize('module,factory', PARSERS)
def test_every_option_has_help_and_shows_its_default(module, factory):
    found = list(options(getattr(importlib.import_module(module), factory)(), module))
    assert found
    for name, parser, action in found:
        assert parser.formatter_class is HelpFormatter, name
        assert action.help, f'{name} {action.option_strings[0]} has no help text'
        shown = HelpFormatter(name)._get_help_string(action) or ''
        flag = action.nargs == 0 or action.required  # on or off (off unless given), or always given
        assert flag or 'default' in shown, f'{name} {action.option_strings[0]}: {shown!r} says no default'
    text = getattr(importlib.import_module(module), factory)().format_help()
    assert '%(' not in text
