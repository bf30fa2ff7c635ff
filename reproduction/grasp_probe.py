"""Which simple hand tables can grasp, by where the object starts (docs/readings.md).

72 tables per case: row 0 (no touch) moves the fingertip in one of the 8
directions; every touched row stops it, or moves it in one of the 8. Each is
evaluated on the 8 starts, and a table grasps when an episode counts a grasp
frame (two fingertips touching the object from opposite sides).

    python reproduction/grasp_probe.py                  # the object's starts 120 px from the goal
    python reproduction/grasp_probe.py --start-ring 40  # ... 40 px from it
"""

from __future__ import annotations

import argparse
import itertools

from ebts_ga.core import HAND, BehaviorTable
from ebts_ga.core.tasks import HandParams
from ebts_sim.hand import HandEvaluator


def table(row0: int, touched: int | None) -> list[int]:
    """Row 0 moves in direction ``row0``; every touched row stops (None) or moves in direction ``touched``."""

    def rule(s: dict[str, int]) -> dict[str, int]:
        if not (s['touch_left'] or s['touch_center'] or s['touch_right']):
            return {'move': 1, 'direction': row0}
        return {'move': 0, 'direction': 0} if touched is None else {'move': 1, 'direction': touched}

    return list(BehaviorTable.from_function(HAND, rule).genome)


def main() -> None:
    """Print, per direction frame and hand count, how many of the 72 tables grasp and from which starts."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--start-ring', type=float, default=HandParams().start_ring_radius, help='px from the goal')
    args = parser.parse_args()
    combos = list(itertools.product(range(8), [None, *range(8)]))
    for frame in ('finger', 'world'):
        for agents in (2, 4):
            ev = HandEvaluator(agents, HandParams(direction_frame=frame, start_ring_radius=args.start_ring))
            try:
                result = ev.evaluate([table(d, t) for d, t in combos])
            finally:
                ev.close()
            grasps = [[e.behaviour.grasp_frames for e in r.episodes] for r in result.evaluations]
            grasping = [g for g in grasps if sum(g) > 0]
            starts = sorted({i for g in grasping for i, n in enumerate(g) if n > 0})
            print(
                f'start ring {args.start_ring:g} px, {frame} frame, {agents} fingertips: {len(grasping)} of '
                f'{len(combos)} tables grasp in some episode; starts with a grasp: {starts}'
            )


if __name__ == '__main__':
    main()
