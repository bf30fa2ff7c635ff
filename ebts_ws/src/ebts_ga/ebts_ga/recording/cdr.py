"""Decoding ROS 2 CDR messages from the ``ros2msg`` definitions an MCAP schema holds, without rclpy.

A bag carries the full definition of every type it records (the root type's
``.msg`` text, then each dependency after a line of ``=`` and ``MSG: pkg/Type``),
so any ROS 2 bag decodes with this module alone, whether or not its packages
are installed. :class:`MessageCodec` compiles a definition once into a tree of
readers; ``decode`` returns plain data (dicts, lists, str, int, float, bytes
for ``uint8``/``byte`` arrays) and ``padding`` the alignment gaps, which the
bag writer zeroes (rclpy leaves whatever the buffer held there before).

Encoding: a 4-byte encapsulation header (``00 01`` little endian, ``00 00``
big endian, then two option bytes), then the fields in order, each aligned
to its size (at most 8) counted from the end of the header; a string is a
uint32 length (with the NUL), the bytes and a NUL; a sequence a uint32 count
and its elements; a fixed array its elements only.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

SEPARATOR = re.compile(r'^={10,}\s*$', re.MULTILINE)
_FIELD = re.compile(r'^(?P<type>[A-Za-z_][\w/]*(?:<=\d+)?(?:\[(?:<=)?\d*\])?)\s+(?P<name>[A-Za-z_]\w*)(?P<rest>.*)$')
_PRIMITIVE_FORMATS = {
    'bool': '?',
    'byte': 'B',
    'char': 'B',
    'uint8': 'B',
    'int8': 'b',
    'int16': 'h',
    'uint16': 'H',
    'int32': 'i',
    'uint32': 'I',
    'int64': 'q',
    'uint64': 'Q',
    'float32': 'f',
    'float64': 'd',
}
_OCTETS = {'byte', 'uint8', 'char'}
ORIGIN = 4  # alignment counts from the end of the encapsulation header

Reader = Callable[[bytes, int, list[tuple[int, int]] | None], tuple[Any, int]]


class CdrError(ValueError):
    """A message does not decode with its definition, or a definition does not parse; the text says where."""


@dataclass(frozen=True)
class FieldDef:
    """One field of a message definition."""

    name: str
    base: str  # a primitive, 'string', 'wstring' or a full type name 'pkg/Type'
    array: int | None  # None: scalar; -1: sequence (bounded or not); n: fixed array of n
    bound: int | None = None  # upper bound of a bounded sequence


def normalise_type(name: str) -> str:
    """'pkg/msg/Type' -> 'pkg/Type' (the form the definitions' MSG: lines use)."""
    parts = name.split('/')
    if len(parts) == 3:
        return f'{parts[0]}/{parts[2]}'
    return name


def parse_definitions(type_name: str, text: str) -> dict[str, list[FieldDef]]:
    """Every type of a concatenated ros2msg definition: full name -> its fields (constants left out)."""
    root = normalise_type(type_name)
    sections = SEPARATOR.split(text)
    types: dict[str, list[FieldDef]] = {}
    for number, section in enumerate(sections):
        lines = section.strip('\n').splitlines()
        name = root
        if number > 0:
            while lines and not lines[0].strip():
                lines.pop(0)
            if not lines or not lines[0].startswith('MSG:'):
                raise CdrError(f'definition of {type_name}: section {number} does not start with "MSG: pkg/Type"')
            name = normalise_type(lines.pop(0)[4:].strip())
        package = name.split('/')[0]
        types[name] = [f for line in lines if (f := _parse_field(line, package, name)) is not None]
    return types


def constants(type_name: str, text: str) -> dict[str, str]:
    """The constants of the root type of a definition: name -> value text (e.g. WorkerEvent's JOINED -> '0')."""
    root = SEPARATOR.split(text)[0]
    found = {}
    for line in root.splitlines():
        match = _FIELD.match(line.split('#', 1)[0].strip())
        if match and match['rest'].lstrip().startswith('='):
            found[match['name']] = match['rest'].lstrip()[1:].strip()
    return found


def _parse_field(line: str, package: str, owner: str) -> FieldDef | None:
    text = line.strip()
    if not text or text.startswith('#'):
        return None
    match = _FIELD.match(text)
    if match is None:
        raise CdrError(f'definition of {owner}: cannot read the line {text!r}')
    rest = match['rest'].lstrip()
    if rest.startswith('='):
        return None  # a constant
    type_token = match['type']
    array: int | None = None
    bound: int | None = None
    if type_token.endswith(']'):
        type_token, dims = type_token[:-1].split('[', 1)
        if dims == '':
            array = -1
        elif dims.startswith('<='):
            array, bound = -1, int(dims[2:])
        else:
            array = int(dims)
    base = re.sub(r'<=\d+$', '', type_token)  # bounded strings read as strings
    if base not in _PRIMITIVE_FORMATS and base not in ('string', 'wstring'):
        if base == 'Header':
            base = 'std_msgs/Header'
        elif '/' not in base:
            base = f'{package}/{base}'
        base = normalise_type(base)
    return FieldDef(match['name'], base, array, bound)


def _is_flat(defs: list[FieldDef]) -> bool:
    """A message of scalar numbers only (no bool: its 0/1 is checked), whose layout needs no walk."""
    return bool(defs) and all(f.array is None and f.base in _PRIMITIVE_FORMATS and f.base != 'bool' for f in defs)


def _slack(types: dict[str, list[FieldDef]], root: str) -> int | None:
    """Bytes that may follow a message's last field (see ``MessageCodec.decode``); None: no bound."""
    wide = 0

    def visit(name: str, repeated: bool, seen: tuple[str, ...]) -> bool:
        nonlocal wide
        for f in types.get(name, []):
            if f.base in _PRIMITIVE_FORMATS:
                if f.array == -1 and struct.calcsize(_PRIMITIVE_FORMATS[f.base]) == 8:
                    if repeated:
                        return False  # one per element of an outer sequence: no static bound
                    wide += 1
            elif f.base in types and f.base not in seen:
                if not visit(f.base, repeated or f.array == -1, (*seen, f.base)):
                    return False
        return True

    return 3 + 8 * wide if visit(root, False, (root,)) else None


def _align(pos: int, size: int, gaps: list[tuple[int, int]] | None) -> int:
    rem = (pos - ORIGIN) % size
    if rem:
        new = pos + size - rem
        if gaps is not None:
            gaps.append((pos, new))
        return new
    return pos


def _element_count(
    buf: bytes, pos: int, gaps: list[tuple[int, int]] | None, fixed: int, count_reader: Reader, where: str
) -> tuple[int, int]:
    """The element count of an array of messages (its fixed size, or the sequence's uint32) and where they start."""
    if fixed >= 0:
        return fixed, pos
    count, pos = count_reader(buf, pos, gaps)
    if count > len(buf) - pos:  # every element takes at least one byte
        raise CdrError(f'{where}: a sequence of {count} elements is longer than the message')
    return count, pos


class _Compiler:
    """Builds the reader of each type once (per byte order)."""

    def __init__(self, types: dict[str, list[FieldDef]], order: str):
        self.types = types
        self.order = order
        self.readers: dict[str, Reader] = {}

    def message(self, name: str) -> Reader:
        if name in self.readers:
            return self.readers[name]
        if name not in self.types:
            raise CdrError(f'the definition does not include {name}')
        fields: list[tuple[str, Reader]] = []

        def read(buf: bytes, pos: int, gaps: list[tuple[int, int]] | None) -> tuple[Any, int]:
            out = {}
            for field_name, reader in fields:
                out[field_name], pos = reader(buf, pos, gaps)
            return out, pos

        self.readers[name] = read  # before the fields: a type may not contain itself, but guard recursion
        defs = self.types[name]
        if _is_flat(defs):
            self.readers[name] = self.flat_struct(name, defs)
            return self.readers[name]
        if not defs:
            fields.append(('structure_needs_at_least_one_member', self.primitive('uint8')))
        for f in defs:
            fields.append((f.name, self.field(f)))
        return read

    def flat_struct(self, name: str, defs: list[FieldDef]) -> Reader:
        """A message of scalar numbers only (Time, Point, EpisodeResult...): one unpack per message.

        Its padding depends only on where it starts modulo 8, so there is one layout per start.
        """
        names = [f.name for f in defs]
        layouts = []
        for start in range(8):
            cur, fmt, gaps = start, self.order, []
            for f in defs:
                size = struct.calcsize(_PRIMITIVE_FORMATS[f.base])
                pad = (-cur) % size if size > 1 else 0
                if pad:
                    gaps.append((cur - start, cur - start + pad))
                fmt += f'{pad}x{_PRIMITIVE_FORMATS[f.base]}' if pad else _PRIMITIVE_FORMATS[f.base]
                cur += pad + size
            layouts.append((struct.Struct(fmt), cur - start, gaps))

        def read(buf: bytes, pos: int, gaps: list[tuple[int, int]] | None) -> tuple[Any, int]:
            layout, size, pads = layouts[(pos - ORIGIN) % 8]
            if pos + size > len(buf):
                raise CdrError(f'the message ends inside a {name} at byte {pos}')
            if gaps is not None:
                gaps.extend((pos + a, pos + b) for a, b in pads)
            return dict(zip(names, layout.unpack_from(buf, pos), strict=True)), pos + size

        return read

    def flat_array(self, f: FieldDef, defs: list[FieldDef]) -> Reader:
        """An array of all-number messages (EpisodeResult[]...): one unpack for the whole array.

        The layout depends on the count and where the array starts modulo 8; each is built once.
        """
        names = [d.name for d in defs]
        width = len(names)
        codes = [_PRIMITIVE_FORMATS[d.base] for d in defs]
        sizes = [struct.calcsize(c) for c in codes]
        fixed = f.array if f.array is not None else -1
        count_reader = self.primitive('uint32')
        order = self.order
        layouts: dict[tuple[int, int], tuple[struct.Struct, int, list[tuple[int, int]]]] = {}
        where = f.name

        def layout(count: int, start: int) -> tuple[struct.Struct, int, list[tuple[int, int]]]:
            cur, fmt, gaps = start, order, []
            for _ in range(count):
                for code, size in zip(codes, sizes, strict=True):
                    pad = (-cur) % size if size > 1 else 0
                    if pad:
                        gaps.append((cur - start, cur - start + pad))
                        fmt += f'{pad}x'
                    fmt += code
                    cur += pad + size
            return struct.Struct(fmt), cur - start, gaps

        def read(buf: bytes, pos: int, gaps: list[tuple[int, int]] | None) -> tuple[Any, int]:
            count, pos = _element_count(buf, pos, gaps, fixed, count_reader, where)
            key = (count, (pos - ORIGIN) % 8)
            found = layouts.get(key)
            if found is None:
                if len(layouts) > 256:
                    layouts.clear()
                found = layouts[key] = layout(*key)
            unpacker, size, pads = found
            if pos + size > len(buf):
                raise CdrError(f'{where}: an array of {count} elements runs past the end of the message')
            if gaps is not None:
                gaps.extend((pos + a, pos + b) for a, b in pads)
            values = unpacker.unpack_from(buf, pos)
            items = [dict(zip(names, values[i : i + width])) for i in range(0, len(values), width)]  # noqa: B905
            return items, pos + size

        return read

    def element(self, base: str) -> Reader:
        if base in _PRIMITIVE_FORMATS:
            return self.primitive(base)
        if base == 'string':
            return self.string()
        if base == 'wstring':
            return self.wstring()
        return self.message(base)

    def field(self, f: FieldDef) -> Reader:
        if f.array is None:
            return self.element(f.base)
        if f.base in _PRIMITIVE_FORMATS:
            return self.primitive_array(f)
        if _is_flat(self.types.get(f.base, [])):
            return self.flat_array(f, self.types[f.base])
        element = self.element(f.base)
        fixed = f.array
        count_reader = self.primitive('uint32')
        where = f.name

        def read(buf: bytes, pos: int, gaps: list[tuple[int, int]] | None) -> tuple[Any, int]:
            count, pos = _element_count(buf, pos, gaps, fixed, count_reader, where)
            items = []
            for _ in range(count):
                item, pos = element(buf, pos, gaps)
                items.append(item)
            return items, pos

        return read

    def primitive(self, base: str) -> Reader:
        unpack = struct.Struct(self.order + _PRIMITIVE_FORMATS[base]).unpack_from
        size = struct.calcsize(_PRIMITIVE_FORMATS[base])
        is_bool = base == 'bool'

        def read(buf: bytes, pos: int, gaps: list[tuple[int, int]] | None) -> tuple[Any, int]:
            rem = (pos - ORIGIN) % size  # _align, inlined: this is the hottest reader
            if rem:
                if gaps is not None:
                    gaps.append((pos, pos + size - rem))
                pos += size - rem
            if pos + size > len(buf):
                raise CdrError(f'the message ends inside a {base} at byte {pos}')
            if is_bool and buf[pos] > 1:
                raise CdrError(f'a bool at byte {pos} holds {buf[pos]}')
            return unpack(buf, pos)[0], pos + size

        return read

    def primitive_array(self, f: FieldDef) -> Reader:
        code = _PRIMITIVE_FORMATS[f.base]
        size = struct.calcsize(code)
        octets = f.base in _OCTETS
        fixed = f.array if f.array is not None else -1
        count_reader = self.primitive('uint32')
        order = self.order
        where = f.name

        def read(buf: bytes, pos: int, gaps: list[tuple[int, int]] | None) -> tuple[Any, int]:
            if fixed >= 0:
                count = fixed
            else:
                count, pos = count_reader(buf, pos, gaps)
            if count and size > 1:
                pos = _align(pos, size, gaps)
            end = pos + count * size
            if end > len(buf):
                raise CdrError(f'{where}: an array of {count} {f.base} runs past the end of the message')
            if octets:
                return bytes(buf[pos:end]), end
            values = list(struct.unpack_from(f'{order}{count}{code}', buf, pos))
            if code == '?' and any(b > 1 for b in buf[pos:end]):
                raise CdrError(f'{where}: a bool array holds values other than 0 and 1')
            return values, end

        return read

    def string(self) -> Reader:
        count_reader = self.primitive('uint32')

        def read(buf: bytes, pos: int, gaps: list[tuple[int, int]] | None) -> tuple[Any, int]:
            length, pos = count_reader(buf, pos, gaps)
            end = pos + length
            if length == 0 or end > len(buf):
                raise CdrError(f'a string of length {length} at byte {pos} does not fit the message')
            if buf[end - 1] != 0:
                raise CdrError(f'the string at byte {pos} is not NUL-terminated')
            try:
                return bytes(buf[pos : end - 1]).decode('utf-8'), end
            except UnicodeDecodeError as exc:
                raise CdrError(f'the string at byte {pos} is not UTF-8 ({exc.reason})') from None

        return read

    def wstring(self) -> Reader:
        count_reader = self.primitive('uint32')
        order = self.order

        def read(buf: bytes, pos: int, gaps: list[tuple[int, int]] | None) -> tuple[Any, int]:
            length, pos = count_reader(buf, pos, gaps)  # characters (Fast DDS: 4 bytes each, no terminator)
            end = pos + 4 * length
            if end > len(buf):
                raise CdrError(f'a wstring of {length} characters at byte {pos} does not fit the message')
            chars = struct.unpack_from(f'{order}{length}I', buf, pos)
            return ''.join(map(chr, chars)), end

        return read


class MessageCodec:
    """Decodes the CDR messages of one type, compiled from its ros2msg definition."""

    def __init__(self, type_name: str, definition: str):
        self.type_name = type_name
        types = parse_definitions(type_name, definition)
        root = normalise_type(type_name)
        self._readers = {order: _Compiler(types, order).message(root) for order in ('<', '>')}
        self.slack = _slack(types, root)

    def _walk(self, data: bytes, gaps: list[tuple[int, int]] | None) -> tuple[dict[str, Any], int]:
        if len(data) < ORIGIN:
            raise CdrError(f'{len(data)} bytes are too few for a CDR message')
        if data[0] != 0 or data[1] not in (0, 1):
            raise CdrError(f'unknown CDR encapsulation {data[:2].hex()} (expected 0000 or 0001)')
        try:
            value, end = self._readers['<' if data[1] == 1 else '>'](data, ORIGIN, gaps)
        except struct.error as exc:
            raise CdrError(f'truncated message ({exc})') from None
        except RecursionError:
            raise CdrError('the definition nests without end') from None
        return value, end

    def decode(self, data: bytes) -> dict[str, Any]:
        """The message as a dict of its fields; CdrError if it does not fit the definition.

        After the last field may follow the final padding to 4 bytes and, for each
        sequence of 8-byte numbers in the type, 8 more: Fast CDR sizes its buffer
        for an empty one as if it were aligned (rclpy serializes ``JointState``
        with an empty ``position`` 8 bytes longer than its fields).
        """
        value, end = self._walk(data, None)
        if self.slack is not None and len(data) - end > self.slack:
            raise CdrError(f'{len(data) - end} bytes follow the end of the message')
        return value

    def canonical(self, data: bytes) -> bytes:
        """``data`` with every alignment gap and the final padding zeroed (same length, same values)."""
        gaps: list[tuple[int, int]] = []
        _, end = self._walk(data, gaps)
        gaps.append((end, len(data)))
        return _zeroed(data, gaps)

    def content(self, data: bytes) -> bytes:
        """The bytes of the message's values alone: gaps zeroed, nothing after the last field.

        Equal values give equal bytes whoever serialized them (signatures are
        computed over these), however much slack the serializer appended.
        """
        gaps: list[tuple[int, int]] = []
        _, end = self._walk(data, gaps)
        return _zeroed(data[:end], gaps)


def _zeroed(data: bytes, gaps: list[tuple[int, int]]) -> bytes:
    if all(not any(data[a:b]) for a, b in gaps):
        return data
    out = bytearray(data)
    for a, b in gaps:
        out[a:b] = bytes(b - a)
    return bytes(out)


@lru_cache(maxsize=512)
def compiled(type_name: str, definition: str) -> MessageCodec:
    """The codec of a type and definition, compiled once per process (readers and writer share it)."""
    return MessageCodec(type_name, definition)
