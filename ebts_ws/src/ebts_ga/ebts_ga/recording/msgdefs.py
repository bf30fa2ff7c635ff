"""ROS 2 message definitions as rosbag2 stores them in MCAP schemas (``ros2msg``).

The text of a type's ``.msg`` file followed by that of every type it uses,
depth first, each after a line of 80 ``=`` and a ``MSG: pkg/Type`` line --
what rosbag2, Foxglove and rosbags expect. The files come from the installed
packages (the ament index), so the record always matches the code that wrote it.
"""

from __future__ import annotations

import json
import re
from functools import cache
from pathlib import Path

from ament_index_python.packages import get_package_share_directory

PRIMITIVES = {
    'bool',
    'byte',
    'char',
    'float32',
    'float64',
    'int8',
    'uint8',
    'int16',
    'uint16',
    'int32',
    'uint32',
    'int64',
    'uint64',
    'string',
    'wstring',
}
SEPARATOR = '=' * 80


def split_type(type_name: str) -> tuple[str, str]:
    """'pkg/msg/Type' or 'pkg/Type' -> ('pkg', 'Type')."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f'not a message type name: {type_name!r}')


def _share(package: str) -> Path:
    return Path(get_package_share_directory(package)) / 'msg'


@cache
def msg_text(type_name: str) -> str:
    """The .msg file of a type, as installed."""
    package, name = split_type(type_name)
    return (_share(package) / f'{name}.msg').read_text()


def field_types(text: str, package: str) -> list[str]:
    """Full names ('pkg/Type') of the non-primitive field types of a .msg text, in order."""
    found = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        type_token = line.split(None, 1)[0]
        if re.match(r'^\S+\s+[A-Z0-9_]+\s*=', line):
            continue  # a constant
        base = re.sub(r'\[.*\]$', '', type_token)
        base = re.sub(r'<=\d+$', '', base)
        if base in PRIMITIVES:
            continue
        if base == 'Header':
            base = 'std_msgs/Header'
        found.append(base if '/' in base else f'{package}/{base}')
    return found


@cache
def message_definition(type_name: str) -> str:
    """The concatenated definition of ``type_name`` and its dependencies."""
    package, name = split_type(type_name)
    order: list[str] = []

    def visit(full: str) -> None:
        pkg, _ = split_type(full)
        for dep in field_types(msg_text(full), pkg):
            if dep not in order:
                order.append(dep)
                visit(dep)

    root = f'{package}/{name}'
    visit(root)
    parts = [msg_text(root).rstrip('\n')]
    for dep in order:
        parts.append(f'{SEPARATOR}\nMSG: {dep}\n{msg_text(dep).rstrip(chr(10))}')
    return '\n'.join(parts) + '\n'


@cache
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash rosidl generated for a type ('' if unknown)."""
    try:
        package, name = split_type(type_name)
        doc = json.loads((_share(package) / f'{name}.json').read_text())
    except (OSError, ValueError, LookupError):  # LookupError: a package the ament index does not know
        return ''
    wanted = f'{package}/msg/{name}'
    for entry in doc.get('type_hashes', []):
        if entry.get('type_name') == wanted:
            return str(entry.get('hash_string', ''))
    return ''
