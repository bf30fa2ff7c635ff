"""Times as the bag verbs take and show them: offsets from the bag's start, or absolute instants."""

from __future__ import annotations

from datetime import UTC, datetime


def parse_time(text: str, bag_start_ns: int) -> int:
    """A ``--start``/``--end`` value as nanoseconds since the epoch.

    Seconds from the bag's first message (``12.5``), or an absolute time: an
    ISO 8601 instant (``2026-12-13T23:04:17Z``) or epoch nanoseconds with a
    leading ``@`` (``@1797203057121441460``). ValueError says what it expected.
    """
    value = text.strip()
    if value.startswith('@'):
        try:
            return int(value[1:])
        except ValueError:
            raise ValueError(f'{text!r}: @ must be followed by integer nanoseconds since the epoch') from None
    try:
        seconds = float(value)
    except ValueError:
        pass
    else:
        if seconds != seconds or seconds in (float('inf'), float('-inf')):
            raise ValueError(f'{text!r}: a time must be finite')
        return bag_start_ns + round(seconds * 1e9)
    try:
        instant = datetime.fromisoformat(value.replace('Z', '+00:00'))
    except ValueError:
        raise ValueError(
            f'{text!r} is not a time: give seconds from the bag start (12.5), an ISO 8601 time or @nanoseconds'
        ) from None
    if instant.tzinfo is None:
        instant = instant.replace(tzinfo=UTC)
    return round(instant.timestamp() * 1e9)


def show_time(ns: int) -> str:
    """As ``ros2 bag info`` shows an instant, in local time: 'Dec  3 2026 23:04:17.121441460 (1796339057.121441460)'."""
    seconds, rest = divmod(ns, 1_000_000_000)
    wall = datetime.fromtimestamp(seconds).strftime('%b %e %Y %H:%M:%S')
    return f'{wall}.{rest:09d} ({seconds}.{rest:09d})'


def show_duration(ns: int) -> str:
    """Seconds with nanosecond digits, as ``ros2 bag info`` shows a duration."""
    seconds, rest = divmod(ns, 1_000_000_000)
    return f'{seconds}.{rest:09d}s'
