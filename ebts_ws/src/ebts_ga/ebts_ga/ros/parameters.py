"""Declaring a node's parameters once, and reading them back checked.

Parameters are declared with dynamic typing and then checked against the
type of their default here, so that ``-p crossover_rate:=1`` (an integer for
a float) simply works and a wrong value (``-p agents:=two``) gives a one-line
error naming the parameter instead of a traceback.
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node


class ParameterError(ValueError):
    """A parameter has a value of the wrong type."""


def _checked(name: str, value: Any, default: object) -> Any:
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(default, int):
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif isinstance(default, float):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif isinstance(default, str):
        if isinstance(value, str):
            return value
    else:
        return value
    raise ParameterError(f'parameter {name} must be a {type(default).__name__}, got {value!r}')


def declare_and_read(node: Node, specs: dict[str, tuple[object, str]]) -> dict[str, Any]:
    """Declare ``{name: (default, description)}`` on ``node`` and return the checked values."""
    for name, (default, text) in specs.items():
        node.declare_parameter(name, default, ParameterDescriptor(description=text, dynamic_typing=True))
    return {name: _checked(name, node.get_parameter(name).value, default) for name, (default, _) in specs.items()}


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
