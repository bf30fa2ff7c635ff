"""One libm for PyBullet on every x86-64 host: glibc told not to pick its FMA builds of sin, cos, exp, pow...

Why: PyBullet calls libm's sin, cos, acos, atan2, exp, pow (a multibody's
joints turn through them). glibc picks each of those at load time by the
CPU: an FMA build on hosts with FMA and AVX2, another on FMA4 hosts, the
SSE2 one elsewhere, and they may round the last bit differently. The hand
task's numbers were seen to change with that choice alone. glibc picks
an FMA build only where both FMA and AVX2 are usable, so the glibc tunable
``glibc.cpu.hwcaps=-AVX2,-FMA4`` makes every host take the SSE2 build (or
its AVX compilation: the same C code, the same bits). FMA itself stays
usable: EBTS's compiled kernels call libm's ``fma``, exactly rounded
either way, and glibc's software one made the collective task 2 to 3 times
as slow (docs/determinism.md, 2026-12-24). The tunable changes nothing else
that EBTS runs (numpy and OpenBLAS read the CPU themselves, and EBTS's own
trigonometry is ``ebts_ga.core.portable_math``). A tunable is read once, when a process
starts, so a process that simulates starts itself again with it
(:func:`restart_with_portable_libm`) before anything else.
"""

from __future__ import annotations

import os
import platform
import sys
from collections.abc import Mapping

TUNABLE = 'glibc.cpu.hwcaps'
MASK = '-AVX2,-FMA4'  # the CPU features whose libm builds glibc must not pick
ENV = 'GLIBC_TUNABLES'


def _applies() -> bool:
    """Whether this host's libm is glibc's x86-64 one, which picks builds by the CPU."""
    return sys.platform == 'linux' and platform.machine() == 'x86_64' and platform.libc_ver()[0] == 'glibc'


def _masked(tunables: str) -> bool:
    for item in tunables.split(':'):
        name, _, value = item.partition('=')
        if name == TUNABLE and set(MASK.split(',')) <= set(value.split(',')):
            return True
    return False


def portable_environment(env: Mapping[str, str]) -> dict[str, str]:
    """``env`` with the tunable that makes glibc pick its baseline libm (other tunables kept)."""
    out = dict(env)
    tunables = out.get(ENV, '')
    if not _masked(tunables):
        items = [item for item in tunables.split(':') if item and not item.startswith(TUNABLE + '=')]
        items.append(f'{TUNABLE}={MASK}')
        out[ENV] = ':'.join(items)
    return out


def started_portable() -> bool:
    """Whether this process started with glibc told to pick its baseline libm (always true where none picks).

    Read from the environment the process started with (``/proc/self/environ``),
    which a later change of ``os.environ`` cannot fake.
    """
    if not _applies():
        return True
    try:
        with open('/proc/self/environ', 'rb') as f:
            initial = f.read().split(b'\0')
    except OSError:
        initial = [f'{k}={v}'.encode() for k, v in os.environ.items()]
    for entry in initial:
        if entry.startswith(ENV.encode() + b'='):
            return _masked(entry[len(ENV) + 1 :].decode(errors='replace'))
    return False


def libm_note() -> str:
    """How this process's libm was chosen, as the physics fingerprint names it."""
    libc, version = platform.libc_ver()
    chosen = 'baseline libm' if started_portable() else 'libm chosen by the CPU'
    return f'{libc or "libc"} {version or "unknown"}, {chosen}'


def restart_with_portable_libm() -> None:
    """Start this process again, same pid and arguments, with the tunable, unless it started with it.

    Call it first thing in an executable that simulates: nothing done before
    it survives. Its process stays the same one (exec), so its parent, its
    pid and a death signal set for it are kept.
    """
    if started_portable():
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, list(sys.orig_argv), portable_environment(os.environ))
