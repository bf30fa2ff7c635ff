"""Declaring a node's parameters once, and reading them back checked.

Parameters are declared with dynamic typing and then checked against the
type of their default here, so that ``-p crossover_rate:=1`` (an integer for
a float) simply works and a wrong value (``-p agents:=two``) gives a one-line
error naming the parameter instead of a traceback.
"""

from __future__ import annotations

import difflib
import json
import sys
from collections.abc import Sequence
from typing import Any

import yaml
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from ..core.typed_values import json_object, like_default


class ParameterError(ValueError):
    """A parameter has a value of the wrong type."""


def _checked(name: str, value: Any, default: object) -> Any:
    try:
        return like_default(f'parameter {name}', value, default)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None


def declare_and_read(node: Node, specs: dict[str, tuple[object, str]]) -> dict[str, Any]:
    """Declare ``{name: (default, description)}`` on ``node`` and return the checked values.

    The parameters are read-only: a node reads them once, at start, so ``ros2 param set``
    is refused rather than accepted and ignored.

    ParameterError if an override names a parameter the node does not declare
    (a typo would otherwise be ignored, and a default used): from ``-p`` or from
    the node's own section of a ``--params-file``. A ``/**`` section may hold
    other nodes' parameters (read from the process's own ``--params-file`` arguments).
    """
    for name, (default, text) in specs.items():
        node.declare_parameter(
            name, default, ParameterDescriptor(description=text, dynamic_typing=True, read_only=True)
        )
    shared = _wildcard_parameters(sys.argv)
    overrides = getattr(node, '_parameter_overrides', {})  # rclpy keeps no public list of them
    entries: dict[str, dict[str, Any]] = {}  # JSON-object parameter -> its entries set one by one
    for name in sorted(overrides):
        head, _, key = name.partition('.')
        if key and head in specs and head in JSON_OBJECTS:
            entries.setdefault(head, {})[key] = overrides[name].value
        elif not (node.has_parameter(name) or name in shared or name.startswith(ROS_OWN_PREFIXES)):
            close = difflib.get_close_matches(name, list(specs), n=1)
            hint = f"did you mean '{close[0]}'?" if close else '--help lists the parameters'
            raise ParameterError(f"unknown parameter '{name}' ({hint})")
    values = {name: _checked(name, node.get_parameter(name).value, default) for name, (default, _) in specs.items()}
    for head, given in entries.items():
        values[head] = json.dumps({**_json_object(head, values[head]), **given})
    return values


# String parameters that hold a JSON object; each entry can also be set alone: -p task_params.robot_radius:=25
JSON_OBJECTS = frozenset({'task_params', 'task_params_override'})


ROS_OWN_PREFIXES = ('qos_overrides.',)  # read by rclpy itself when publishers and subscriptions are made


def _json_object(name: str, text: str) -> dict[str, Any]:
    try:
        return json_object(f'parameter {name}', text)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None


def _wildcard_parameters(argv: Sequence[str]) -> set[str]:
    """Names set in the ``/**`` sections of the ``--params-file`` files of ``argv``."""
    names: set[str] = set()
    ros = False
    for i, arg in enumerate(argv):
        if arg == '--ros-args':
            ros = True
        elif arg == '--':
            ros = False
        elif ros and arg == '--params-file' and i + 1 < len(argv):
            try:
                with open(argv[i + 1]) as f:
                    doc = yaml.safe_load(f)
            except (OSError, yaml.YAMLError):
                continue  # rcl has refused or will refuse it, saying why
            section = doc.get('/**', {}) if isinstance(doc, dict) else {}
            params = section.get('ros__parameters', {}) if isinstance(section, dict) else {}
            names |= set(_flattened(params))
    return names


def _flattened(params: Any, prefix: str = '') -> list[str]:
    if not isinstance(params, dict):
        return [prefix[:-1]] if prefix else []
    return [name for key, value in params.items() for name in _flattened(value, f'{prefix}{key}.')]


def usage_text(command: str, summary: str, specs: dict[str, tuple[object, str]]) -> str:
    """``--help`` text of a node: how to call it, what it does, and each parameter with its default."""
    lines = [
        f'usage: ros2 run {command} [--ros-args -p NAME:=VALUE ... | --params-file FILE]',
        '',
        summary,
        '',
        'parameters:',
    ]
    lines += [f'  {name} (default {default!r}): {text}' for name, (default, text) in specs.items()]
    return '\n'.join(lines)
