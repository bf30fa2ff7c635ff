"""A live arena stepped from outside computes exactly what evaluate() computes."""

import numpy as np
import pytest

from ebts_ga.core import BehaviorTable, get_task
from ebts_sim.evaluators import make_evaluator
from ebts_sim.live_arena import LiveArena


@pytest.mark.parametrize(
    'task,agents,episode', [('collective', 2, 3), ('collective', 4, 6), ('hand', 2, 1), ('hand', 4, 5)]
)
def test_a_table_driven_arena_replays_the_evaluation_frame_by_frame(task, agents, episode):
    spec = get_task(task).spec
    genome = np.random.default_rng(agents * 10 + episode).integers(0, 2, spec.genome_length)
    table = BehaviorTable(spec, genome)
    reference = make_evaluator(task, agents).evaluate([genome], episodes=[episode], record=True)
    arena = LiveArena(task, agents)
    try:
        arena.reset(episode)
        states = [arena.state()]
        while not arena.done:
            frame = arena.sense()
            assert frame.frame == len(states)
            arena.step(arena.table_commands(table.lookup(frame.bits)))
            states.append(arena.state())
        expected = reference.traces[0].frames
        assert len(states) == len(expected) == arena.frames + 1
        for got, want in zip(states, expected, strict=True):
            for key, value in want.items():
                if value is not None:
                    assert np.array_equal(np.asarray(got[key]), np.asarray(value)), key
        assert arena.outcome() == reference.evaluations[0].episodes[0]
    finally:
        arena.close()


def test_an_arena_refuses_an_episode_it_does_not_have():
    arena = LiveArena('collective', 2)
    with pytest.raises(ValueError, match='episode must be 0..7'):
        arena.reset(8)
    arena.close()
