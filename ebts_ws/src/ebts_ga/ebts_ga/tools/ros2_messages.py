"""ROS interface types by name, messages as YAML, and messages filled from YAML: the fallback ``ros2``'s needs.

ros2cli takes these from rosidl_runtime_py, which the package index does not
carry (neither does it carry ros2cli). Output follows rosidl_runtime_py's
``message_to_yaml``: fields in definition order, nested messages as nested
mappings, arrays as lists, and arrays and strings longer than the truncation
length cut there with ``'...'`` appended.
"""

from __future__ import annotations

import array
import importlib
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np
import yaml

TRUNCATE_LENGTH = 128  # ros2 topic echo's default


class InterfaceError(ValueError):
    """A type name that names no interface of that kind, or values that do not fit a message."""


def interface_type(name: str, kind: str) -> Any:
    """The class of ``pkg/msg/Type`` (or ``pkg/Type``) for kind ``msg`` or ``srv``; InterfaceError if none."""
    parts = name.split('/')
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or parts[1] != kind or not all(parts):
        raise InterfaceError(f'The passed {"message" if kind == "msg" else "service"} type is invalid')
    try:
        found = getattr(importlib.import_module(f'{parts[0]}.{kind}'), parts[2])
    except (ImportError, AttributeError, ValueError):
        raise InterfaceError(f'The passed {"message" if kind == "msg" else "service"} type is invalid') from None
    if kind == 'srv' and not (hasattr(found, 'Request') and hasattr(found, 'Response')):
        raise InterfaceError('The passed type is not a service')
    return found


def is_message(value: Any) -> bool:
    """Whether ``value`` is a generated ROS message (as opposed to a field's plain value)."""
    return hasattr(type(value), 'get_fields_and_field_types')


def plain(value: Any, truncate_length: int | None = TRUNCATE_LENGTH) -> Any:
    """A message or field value as YAML-ready data (dicts in field order, lists, str, numbers, bytes)."""
    if is_message(value):
        return {field: plain(getattr(value, field), truncate_length) for field in value.get_fields_and_field_types()}
    if isinstance(value, (array.array, np.ndarray)):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = [plain(v, truncate_length) for v in value]
        if truncate_length is not None and len(items) > truncate_length:
            items = items[:truncate_length] + ['...']
        return items
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, str) and truncate_length is not None and len(value) > truncate_length:
        return value[:truncate_length] + '...'
    return value


def to_yaml(value: Any, truncate_length: int | None = TRUNCATE_LENGTH) -> str:
    """A message (or a field of one) as ``ros2 topic echo`` prints it, without the ``---`` line."""
    return yaml.safe_dump(plain(value, truncate_length), allow_unicode=True, width=sys.maxsize, sort_keys=False)


def _element_type(field_type: str) -> Any:
    """The message class of a field typed as an array of messages ('sequence<pkg/T>', 'pkg/T[3]'), else None."""
    base = field_type.removeprefix('sequence<').split('>')[0].split(',')[0].split('[')[0]
    if base == field_type or '/' not in base:
        return None
    return interface_type(base, 'msg')


def fill(message: Any, values: Any) -> Any:
    """Set ``message``'s fields from a mapping of field names to values (nested for nested messages).

    InterfaceError names the first field that is unknown or whose value does not fit.
    """
    if values is None:
        return message
    if not isinstance(values, Mapping):
        raise InterfaceError(f'expected a mapping of field names to values, got {values!r}')
    fields = message.get_fields_and_field_types()
    for name, value in values.items():
        if name not in fields:
            raise InterfaceError(f"'{type(message).__name__}' has no field '{name}'")
        current = getattr(message, name)
        element = _element_type(fields[name])
        try:
            if is_message(current):
                fill(current, value)
            elif element is not None and isinstance(value, list):
                setattr(message, name, [fill(element(), v) for v in value])
            else:
                setattr(message, name, value)
        except InterfaceError:
            raise
        except (AssertionError, TypeError, ValueError, AttributeError) as exc:
            raise InterfaceError(f"field '{name}' ({fields[name]}) cannot take {value!r}: {exc}") from None
    return message
