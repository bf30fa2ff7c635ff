"""Genomes: arrays of 0/1 bits, and their one text form (a string of '0' and '1').

Every place that turns a genome into text or back (table files, GA
checkpoints, ``--genome`` arguments) uses these functions, so there is one
codec and one set of checks.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

_ZERO = ord('0')


def validate_genome(genome: object, length: int) -> npt.NDArray[np.uint8]:
    """Return ``genome`` as a uint8 array of 0/1 of ``length``, or raise ValueError."""
    arr = np.asarray(genome)
    if arr.ndim != 1 or arr.shape[0] != length:
        raise ValueError(f'genome must hold {length} bits, got shape {arr.shape}')
    if arr.dtype == bool:
        return arr.astype(np.uint8)
    if not np.issubdtype(arr.dtype, np.number):
        raise ValueError(f'genome must be numeric 0/1, got dtype {arr.dtype}')
    if not np.all((arr == 0) | (arr == 1)):
        bad = np.flatnonzero((arr != 0) & (arr != 1))[0]
        raise ValueError(f'genome bit {bad} is {arr[bad].item()!r}, not 0 or 1')
    return arr.astype(np.uint8)


def genome_to_string(bits: npt.ArrayLike) -> str:
    """A genome as a string of '0'/'1', in order."""
    return ''.join('1' if b else '0' for b in np.asarray(bits).ravel())


def genome_from_string(text: str, length: int | None = None) -> npt.NDArray[np.uint8]:
    """The genome a string of '0'/'1' spells; ValueError names the first bad character or the length."""
    bad = next((i for i, c in enumerate(text) if c not in '01'), None)
    if bad is not None:
        raise ValueError(f'genome character {bad} is {text[bad]!r}, not 0 or 1')
    if length is not None and len(text) != length:
        raise ValueError(f'genome has {len(text)} bits, {length} are needed')
    return (np.frombuffer(text.encode('ascii'), dtype=np.uint8) - _ZERO).astype(np.uint8)


def genomes_to_strings(genomes: npt.ArrayLike) -> list[str]:
    """Each row of a (k, G) array as a '0'/'1' string."""
    return [genome_to_string(g) for g in np.asarray(genomes)]


def genomes_from_strings(rows: list[str]) -> npt.NDArray[np.uint8]:
    """Inverse of :func:`genomes_to_strings`: a (k, G) uint8 array."""
    return np.array([genome_from_string(r) for r in rows], dtype=np.uint8)
