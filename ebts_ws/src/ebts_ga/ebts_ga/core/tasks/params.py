"""The base of every task's parameter dataclass: plain-data round trips, checked.

Parameters travel as JSON (RunInfo.task_params_json, run.json, a
``task_params`` override): tuples come back as lists and nested parameter
groups as objects. ``TaskParams.from_dict`` turns them back, checks every
value against the type of its default (numbers are numbers, integers are
integers, lists have the right shape) and names unknown keys, so a bad
override is one clear ValueError before any world is built.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import MISSING, asdict, fields
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

from ..typed_values import like_default

if TYPE_CHECKING:
    from .scoring import ScoringParams

P = TypeVar('P', bound='TaskParams')


def _default(field: dataclasses.Field[Any]) -> Any:
    if field.default is not MISSING:
        return field.default
    if field.default_factory is not MISSING:
        return field.default_factory()
    return None


def _coerce(name: str, value: Any, default: Any) -> Any:
    """``value`` in the type of ``default``, or ValueError naming ``name``."""
    if isinstance(default, TaskParams):
        if not isinstance(value, Mapping):
            raise ValueError(f'{name} must be an object, got {value!r}')
        return type(default).from_dict(value, prefix=f'{name}.')
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ValueError(f'{name} must be a list, got {value!r}')
        if not default:
            return tuple(value)
        # element i is checked against default element i (the last one for longer lists)
        return tuple(_coerce(f'{name}[{i}]', v, default[min(i, len(default) - 1)]) for i, v in enumerate(value))
    return like_default(name, value, default)


class TaskParams:
    """Mixin for a frozen parameter dataclass: ``to_dict`` and a checking ``from_dict``.

    A task's parameters also say how its evaluations are scored (a
    ``scoring`` field), how long a frame is and how big a pixel, and how
    many episodes one evaluation has.
    """

    # fields of each task's dataclass
    scoring: ScoringParams
    frame_seconds: float
    metres_per_px: float
    # The task's structural readings of the paper (which model of a behaviour the text describes): field
    # name -> the value every run had before the field existed. A record (run.json, a bag's RunInfo, a
    # table file) that lacks one was made under that value (from_record, readings_from_record).
    READINGS: ClassVar[dict[str, Any]] = {}

    @property
    def episodes(self) -> int:
        """Episodes per evaluation."""
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (JSON-able)."""
        return asdict(self)  # type: ignore[call-overload, no-any-return]

    @classmethod
    def from_dict(cls: type[P], data: Mapping[str, Any], prefix: str = '') -> P:
        """Inverse of ``to_dict``: missing keys take their defaults; unknown or ill-typed ones are a ValueError."""
        known = {f.name: f for f in fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ValueError(
                f'unknown {cls.__name__} parameters: '
                f'{", ".join(prefix + k for k in unknown)} (known: {", ".join(sorted(known))})'
            )
        values = {k: _coerce(prefix + k, v, _default(known[k])) for k, v in data.items()}
        try:
            return cls(**values)
        except (TypeError, ValueError) as exc:
            raise ValueError(f'{cls.__name__}: {exc}') from None

    @classmethod
    def recorded(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        """Recorded parameters as plain data, a reading the record lacks given its value from before readings."""
        return {**cls.READINGS, **data}

    @classmethod
    def from_record(cls: type[P], data: Mapping[str, Any]) -> P:
        """``from_dict`` of recorded parameters (``recorded``)."""
        return cls.from_dict(cls.recorded(data))

    def readings(self) -> dict[str, Any]:
        """The structural readings of the task model these parameters make, by name."""
        return {name: getattr(self, name) for name in self.READINGS}

    @classmethod
    def readings_from_record(cls, recorded: Mapping[str, Any] | None) -> dict[str, Any]:
        """The readings a record names, those it lacks taking their values from before readings existed."""
        return {**cls.READINGS, **{k: v for k, v in (recorded or {}).items() if k in cls.READINGS}}

    def reading_mismatch(self, recorded: Mapping[str, Any] | None) -> str | None:
        """None if a table recorded with ``recorded`` readings fits this model; else what differs, in words."""
        theirs = self.readings_from_record(recorded)
        differ = [
            f'{name} {json.dumps(theirs[name])} (this model: {json.dumps(value)})'
            for name, value in self.readings().items()
            if theirs[name] != value
        ]
        return '; '.join(differ) or None

    def require_choice(self, name: str, choices: tuple[Any, ...]) -> None:
        """ValueError unless field ``name`` is one of ``choices``."""
        value = getattr(self, name)
        if value not in choices:
            raise ValueError(f'{name} must be one of {", ".join(map(str, choices))}, got {value!r}')

    def require_positive(self, *names: str) -> None:
        """ValueError naming the first of these fields that is not > 0."""
        for name in names:
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0')

    def agent_counts(self) -> range:
        """How many agents this task can have with these parameters."""
        raise NotImplementedError

    def check_agents(self, agents: int) -> None:
        """ValueError unless ``agents`` agents fit these parameters."""
        allowed = self.agent_counts()
        if agents not in allowed:
            raise ValueError(f'agents must be {allowed.start}..{allowed.stop - 1}, got {agents}')
