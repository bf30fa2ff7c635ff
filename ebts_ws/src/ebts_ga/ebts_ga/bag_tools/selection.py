"""Which messages of a bag a verb works on: topics, a time range, a range of generations."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from ..recording.bag_files import Bag, BagError, BagMessage, UndecodableError
from ..recording.cdr import CdrError
from .times import parse_time


def parse_generations(text: str) -> tuple[int | None, int | None]:
    """'A:B' (both included), 'A:' or ':B' -> bounds; ValueError says what it expected."""
    if text.count(':') != 1:
        raise ValueError(f'--generations takes A:B (A to B included), A: or :B, got {text!r}')
    low, high = (part.strip() for part in text.split(':'))
    try:
        bounds = (int(low) if low else None, int(high) if high else None)
    except ValueError:
        raise ValueError(f'--generations takes integers, got {text!r}') from None
    if bounds[0] is not None and bounds[1] is not None and bounds[0] > bounds[1]:
        raise ValueError(f'--generations {text}: the first generation is after the last')
    return bounds


@dataclass(frozen=True)
class Selection:
    """Topics to keep (empty: all) or drop, a log-time range, and generations (messages without one stay)."""

    topics: tuple[str, ...] = ()
    exclude_topics: tuple[str, ...] = ()
    start: str | None = None
    end: str | None = None
    generations: str | None = None

    def check(self, bag: Bag) -> tuple[int | None, int | None, int | None, int | None]:
        """The log-time and generation bounds; BagError for an unknown topic or a bad bound (before any output)."""
        for topic in (*self.topics, *self.exclude_topics):
            if topic not in bag.topics:
                raise BagError(f'the bag has no topic {topic} (it has {", ".join(bag.topics) or "none"})')
        start_ns = bag.start_ns
        try:
            low = parse_time(self.start, start_ns) if self.start is not None else None
            high = parse_time(self.end, start_ns) if self.end is not None else None
            first, last = parse_generations(self.generations) if self.generations is not None else (None, None)
        except ValueError as exc:
            raise BagError(str(exc)) from None
        return low, high, first, last

    def messages(self, bag: Bag) -> Iterator[BagMessage]:
        """The selected messages, in bag order; BagError for an unknown topic or a bad bound."""
        low, high, first, last = self.check(bag)
        return self._chosen(bag, low, high, first, last)

    def _chosen(
        self, bag: Bag, low: int | None, high: int | None, first: int | None, last: int | None
    ) -> Iterator[BagMessage]:
        keep = set(self.topics)
        drop = set(self.exclude_topics)
        by_generation = self.generations is not None
        for m in bag.messages(keep or None):
            if m.topic in drop:
                continue
            if (low is not None and m.log_time < low) or (high is not None and m.log_time > high):
                continue
            if by_generation:
                try:
                    generation = m.schema.decoder(m.data).get('generation')
                except (CdrError, UndecodableError):
                    continue  # its generation cannot be told
                if generation is not None and (
                    (first is not None and generation < first) or (last is not None and generation > last)
                ):
                    continue
            yield m
