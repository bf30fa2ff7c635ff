"""Search-space accounting as in the paper: 2^G possible tables versus trials spent."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class SearchSpace:
    """How much of the 2^G possible tables a run has tried."""

    genome_length: int
    trials: int

    @property
    def tables(self) -> int:
        """Number of possible behavior tables, 2^G (exact)."""
        return 1 << self.genome_length

    @property
    def log10_tables(self) -> float:
        """log10 of 2^G."""
        return self.genome_length * math.log10(2)

    @property
    def log10_fraction(self) -> float:
        """log10 of trials / 2^G (-inf before any trial)."""
        return (math.log10(self.trials) - self.log10_tables) if self.trials else -math.inf

    def describe(self) -> str:
        """One line, e.g. ``2^128 = 3.4e+38 possible tables; 20,000 trials = 5.9e-35 of them``."""
        mantissa, exponent = _sci(self.log10_tables)
        text = f'2^{self.genome_length} = {mantissa:.1f}e+{exponent} possible tables; {self.trials:,} trials'
        if self.trials:
            m, e = _sci(self.log10_fraction)
            text += f' = {m:.1f}e{e:+d} of them'
        return text


def _sci(log10_value: float) -> tuple[float, int]:
    exponent = math.floor(log10_value)
    return 10 ** (log10_value - exponent), exponent
