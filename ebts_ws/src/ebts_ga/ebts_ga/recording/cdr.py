"""CDR messages decoded and re-serialized by rosbags, from the ``ros2msg`` definitions a bag itself holds.

A bag carries the full definition of every type it records (the root type's
``.msg`` text, then each dependency after a line of ``=`` and ``MSG: pkg/Type``),
so any ROS 2 bag decodes without its packages installed. :class:`MessageCodec`
builds a rosbags typestore from one such definition, once per process
(:func:`compiled`). It gives a message as rosbags' object (:meth:`~MessageCodec.message`),
as plain data (:meth:`~MessageCodec.decode`: dicts, lists, str, int, float, and
bytes for ``uint8``/``byte``/``char`` arrays), or re-serialized by rosbags with
every alignment gap zeroed (:meth:`~MessageCodec.canonical`, :meth:`~MessageCodec.content`;
rclpy leaves whatever its buffer held there before).

One thing is ours, for a reason measured: rosbags refuses more than 3 bytes
after a message's last field, but Fast CDR sizes its buffer for an empty
sequence of 8-byte numbers as if it were aligned (rclpy serializes
``JointState`` with an empty ``position`` 8 bytes longer than its fields), so
the slack allowed is counted per type (:func:`slack`).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from functools import lru_cache
from typing import Any

from rosbags.interfaces import Nodetype
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

ORIGIN = 4  # the encapsulation header: 00 01 (little endian) or 00 00 (big endian), then two option bytes
_OCTETS = {'uint8', 'byte', 'char', 'octet'}
_WIDE = {'float64', 'int64', 'uint64', 'double', 'long double'}
# what rosbags' generated readers raise on bytes that do not fit the definition
_UNFIT = (struct.error, UnicodeDecodeError, ValueError, IndexError, TypeError, OverflowError, MemoryError, SerdeError)

Types = dict[str, tuple[list[Any], list[tuple[str, tuple[Any, Any]]]]]
Plain = Callable[[Any], Any]


class CdrError(ValueError):
    """A message does not decode with its definition, or a definition does not parse; the text says why."""


def parse_definitions(type_name: str, text: str) -> Types:
    """Every type of a concatenated ros2msg definition, as rosbags parses it: name -> (constants, fields)."""
    try:
        return get_types_from_msg(text, type_name)
    except (TypesysError, ValueError, IndexError, KeyError, TypeError) as exc:
        raise CdrError(f'definition of {type_name}: {exc}') from None


def constants(type_name: str, text: str) -> dict[str, str]:
    """The constants of the root type of a definition: name -> value text (e.g. WorkerEvent's JOINED -> '0')."""
    found = parse_definitions(full_type_name(type_name), text).get(full_type_name(type_name))
    return {name: str(value) for name, _, value in found[0]} if found else {}


def slack(types: Types, root: str) -> int | None:
    """Bytes that may follow a message's last field: the final padding to 4, and 8 per empty 8-byte sequence.

    None when there is no static bound (such a sequence inside a sequence of messages).
    """
    wide = 0

    def visit(name: str, repeated: bool, seen: tuple[str, ...]) -> bool:
        nonlocal wide
        for _, (kind, desc) in types.get(name, ([], []))[1]:
            inner_kind, inner, inner_repeated = kind, desc, repeated
            if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
                (inner_kind, inner), _ = desc
                inner_repeated = repeated or kind == Nodetype.SEQUENCE
            if inner_kind == Nodetype.BASE:
                if kind == Nodetype.SEQUENCE and inner[0] in _WIDE:
                    if repeated:
                        return False  # one per element of an outer sequence: no static bound
                    wide += 1
            elif inner_kind == Nodetype.NAME and inner not in seen:
                if not visit(inner, inner_repeated, (*seen, inner)):
                    return False
        return True

    return 3 + 8 * wide if visit(root, False, (root,)) else None


def _plain_of(types: Types, name: str, cache: dict[str, Plain]) -> Plain:
    """A function from rosbags' message object of type ``name`` to a dict of plain values."""
    if name in cache:
        return cache[name]
    fields: list[tuple[str, Plain | None]] = []

    def convert(value: Any) -> dict[str, Any]:
        return {key: value_of(getattr(value, key)) if value_of else getattr(value, key) for key, value_of in fields}

    cache[name] = convert  # a type that contains itself converts through this same function
    for key, (kind, desc) in types[name][1]:
        fields.append((key, _plain_field(types, kind, desc, cache)))
    return convert


def _plain_field(types: Types, kind: Any, desc: Any, cache: dict[str, Plain]) -> Plain | None:
    if kind == Nodetype.NAME:
        return _plain_of(types, desc, cache)
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        (inner_kind, inner), _ = desc
        if inner_kind == Nodetype.NAME:
            element = _plain_of(types, inner, cache)
            return lambda values: [element(v) for v in values]
        if inner[0] in _OCTETS:
            return bytes
        if inner[0] in ('string', 'wstring'):
            return list
        return lambda values: values.tolist()  # numpy array -> Python numbers
    return None  # str, int, float and bool as rosbags gives them


def full_type_name(name: str) -> str:
    """'pkg/Type' -> 'pkg/msg/Type' (the form rosbags and rosbag2 use); other names as they are."""
    parts = name.split('/')
    return f'{parts[0]}/msg/{parts[1]}' if len(parts) == 2 else name


class MessageCodec:
    """Decodes and re-serializes the CDR messages of one type, with rosbags, from its ros2msg definition."""

    def __init__(self, type_name: str, definition: str):
        self.type_name = type_name = full_type_name(type_name)
        self.types = parse_definitions(type_name, definition)
        if type_name not in self.types:
            raise CdrError(f'the definition does not define {type_name}')
        store = get_typestore(Stores.EMPTY)
        try:
            store.register(self.types)
            self._msgdef = store.get_msgdef(type_name)
        except (TypesysError, SerdeError, KeyError, ValueError, SyntaxError) as exc:
            raise CdrError(f'definition of {type_name}: {exc}') from None
        self._store = store
        self.slack = slack(self.types, type_name)
        self._plains: dict[str, Plain] = {}
        self._plain = _plain_of(self.types, type_name, self._plains)

    def _read(self, data: bytes) -> tuple[Any, int, bool]:
        if len(data) < ORIGIN:
            raise CdrError(f'{len(data)} bytes are too few for a CDR message')
        if data[0] != 0 or data[1] not in (0, 1):
            raise CdrError(f'unknown CDR encapsulation {bytes(data[:2]).hex()} (expected 0000 or 0001)')
        little = data[1] == 1
        read = self._msgdef.deserialize_cdr_le if little else self._msgdef.deserialize_cdr_be
        try:
            message, pos = read(memoryview(data)[ORIGIN:], 0, self._msgdef.cls, self._store)
        except _UNFIT as exc:
            raise CdrError(f'does not fit {self.type_name} ({type(exc).__name__}: {exc})') from None
        except RecursionError:
            raise CdrError('the definition nests without end') from None
        end = ORIGIN + pos
        if end > len(data):
            raise CdrError(f'truncated message: its fields need {end} bytes, it has {len(data)}')
        if self.slack is not None and len(data) - end > self.slack:
            raise CdrError(f'{len(data) - end} bytes follow the end of the message')
        return message, end, little

    def message(self, data: bytes) -> Any:
        """The message as rosbags' object (numpy arrays for arrays of numbers); CdrError if it does not fit."""
        return self._read(data)[0]

    def decode(self, data: bytes) -> dict[str, Any]:
        """The message as a dict of plain values; CdrError if it does not fit the definition."""
        return self._plain(self._read(data)[0])

    def content(self, data: bytes) -> bytes:
        """The bytes of the message's values alone: serialized again, gaps zeroed, nothing after the last field.

        Equal values give equal bytes whoever serialized them (signatures are
        computed over these), however much slack the serializer appended.
        """
        message, _, little = self._read(data)
        msgdef = self._msgdef
        out = memoryview(bytearray(ORIGIN + msgdef.getsize_cdr(0, message, self._store)))
        out[:ORIGIN] = bytes(data[:2]) + b'\0\0'
        write = msgdef.serialize_cdr_le if little else msgdef.serialize_cdr_be
        write(out[ORIGIN:], 0, message, self._store)
        return bytes(out)

    def plain_of(self, type_name: str) -> Plain:
        """The function from rosbags' object of ``type_name`` (this type or one it holds) to plain data."""
        return _plain_of(self.types, type_name, self._plains)

    def canonical(self, data: bytes) -> bytes:
        """``data`` with every alignment gap and the final padding zeroed (same length, same values)."""
        out = self.content(data)
        return data if out == data[: len(out)] and not any(data[len(out) :]) else out + bytes(len(data) - len(out))


@lru_cache(maxsize=512)
def compiled(type_name: str, definition: str) -> MessageCodec:
    """The codec of a type and definition, built once per process (readers and writer share it)."""
    return MessageCodec(type_name, definition)
