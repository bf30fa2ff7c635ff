"""Plain-data round trips for the tasks' frozen parameter dataclasses.

Parameters travel as JSON (RunInfo.task_params_json, run.json): tuples come
back as lists and nested dataclasses as objects. ``PlainParams.from_dict``
turns them back, checks that numbers are numbers, and names unknown keys.
"""
from __future__ import annotations

import dataclasses
from dataclasses import MISSING, asdict, fields
from typing import Any


def _default(field: dataclasses.Field) -> Any:
    if field.default is not MISSING:
        return field.default
    if field.default_factory is not MISSING:  # type: ignore[misc]
        return field.default_factory()  # type: ignore[misc]
    return None


def _tuples(value: Any) -> Any:
    return tuple(_tuples(v) for v in value) if isinstance(value, (list, tuple)) else value


def _coerce(name: str, value: Any, default: Any) -> Any:
    if dataclasses.is_dataclass(default) and isinstance(value, dict):
        return type(default)(**value)
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ValueError(f'{name} must be a list, got {value!r}')
        return _tuples(value)
    if isinstance(default, (int, float)) and not isinstance(default, bool):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f'{name} must be a number, got {value!r}')
        return type(default)(value) if isinstance(default, float) else value
    return value


class PlainParams:
    """Mixin for a frozen parameter dataclass: ``to_dict`` and a checking ``from_dict``."""

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (JSON-able)."""
        return asdict(self)  # type: ignore[call-overload]

    @classmethod
    def from_dict(cls, data: dict[str, Any]):
        """Inverse of ``to_dict``: missing keys take their defaults; unknown keys are an error."""
        known = {f.name: f for f in fields(cls)}  # type: ignore[arg-type]
        unknown = set(data) - set(known)
        if unknown:
            raise ValueError(f'unknown {cls.__name__} parameters: {sorted(unknown)}')
        return cls(**{k: _coerce(k, v, _default(known[k])) for k, v in data.items()})
