"""Which IP sockets a process has bound, read from /proc (no ss needed)."""

from __future__ import annotations

import ipaddress
import os
import socket
import struct
from dataclasses import dataclass


@dataclass(frozen=True)
class BoundSocket:
    """One IP socket of a process."""

    proto: str  # tcp, tcp6, udp, udp6
    address: str
    port: int

    @property
    def is_loopback(self) -> bool:
        """True when the socket is bound to a loopback address only."""
        return ipaddress.ip_address(self.address).is_loopback


def _decode(hex_addr: str, v6: bool) -> tuple[str, int]:
    addr, port = hex_addr.split(':')
    raw = bytes.fromhex(addr)
    if v6:
        # /proc prints the address as four host-order 32-bit words
        raw = b''.join(struct.pack('<I', struct.unpack('>I', raw[i : i + 4])[0]) for i in range(0, 16, 4))
        text = socket.inet_ntop(socket.AF_INET6, raw)
    else:
        text = socket.inet_ntop(socket.AF_INET, raw[::-1])
    return text, int(port, 16)


def socket_inodes(pid: int) -> set[str]:
    """Inodes of the sockets among a process's open files."""
    inodes = set()
    fd_dir = f'/proc/{pid}/fd'
    for fd in os.listdir(fd_dir):
        try:
            target = os.readlink(os.path.join(fd_dir, fd))
        except OSError:
            continue
        if target.startswith('socket:['):
            inodes.add(target[8:-1])
    return inodes


def bound_sockets(pid: int) -> list[BoundSocket]:
    """Every TCP/UDP socket (v4 and v6) that process ``pid`` holds."""
    inodes = socket_inodes(pid)
    found = []
    for proto in ('tcp', 'tcp6', 'udp', 'udp6'):
        with open(f'/proc/{pid}/net/{proto}') as table:
            next(table)
            for line in table:
                fields = line.split()
                if fields[9] in inodes:
                    address, port = _decode(fields[1], proto.endswith('6'))
                    found.append(BoundSocket(proto, address, port))
    return found
