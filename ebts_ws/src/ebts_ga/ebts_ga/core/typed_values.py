"""Values checked against the type of their default, and JSON objects in text: one rule for every parameter.

Numbers are numbers (an integer is accepted where a float is the default, a
boolean never), integers are integers, booleans are true or false and strings
are strings; a default of any other type takes the value as it is.
"""

from __future__ import annotations

import json
from typing import Any


def like_default(name: str, value: Any, default: Any) -> Any:
    """``value`` in the type of ``default`` (an int as a float where a float is due); ValueError naming ``name``."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f'{name} must be true or false, got {value!r}')
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f'{name} must be an integer, got {value!r}')
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f'{name} must be a number, got {value!r}')
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ValueError(f'{name} must be a string, got {value!r}')
        return value
    return value


def json_object(name: str, text: str) -> dict[str, Any]:
    """The JSON object that ``text`` holds ('' or blanks: an empty one); ValueError naming ``name``."""
    if not text.strip():
        return {}
    try:
        value = json.loads(text)
    except ValueError as exc:
        raise ValueError(f'{name} is not JSON: {exc}') from None
    if not isinstance(value, dict):
        raise ValueError(f'{name} must be a JSON object, got {text!r}')
    return value
