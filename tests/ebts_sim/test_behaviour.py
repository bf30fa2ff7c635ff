"""What the agents do that the paper describes, counted per episode: robot contact, obstruction, grasps."""

from __future__ import annotations

import numpy as np
import pytest

from ebts_ga.core import HAND, BehaviorTable
from ebts_ga.core.tasks import CollectiveParams, HandParams
from ebts_sim.collective import CollectiveEvaluator
from ebts_sim.hand import HandEvaluator

FAST = np.ones(128, dtype=np.uint8)  # both wheels fast in every row: every robot drives at the object


def pairs_touching(robots: np.ndarray, reach: float) -> bool:
    d = robots[:, None, :] - robots[None, :, :]
    far = np.hypot(d[..., 0], d[..., 1]) + np.eye(len(robots)) * 1e9
    return bool((far <= reach).any())


@pytest.mark.parametrize('contact', ['block', 'shove'])
def test_robot_contact_frames_are_the_frames_that_end_with_two_robots_touching(contact):
    params = CollectiveParams(robot_contact=contact)
    ev = CollectiveEvaluator(4, params)
    try:
        genomes = np.concatenate([FAST[None], np.random.default_rng(2).integers(0, 2, (5, 128), dtype=np.uint8)])
        result = ev.evaluate(genomes, episodes=[0, 3], record=True)
    finally:
        ev.close()
    counted = [e.behaviour.robot_contact_frames for r in result.evaluations for e in r.episodes]
    reach = 2 * params.robot_radius + 0.5
    traced = [sum(pairs_touching(f['robots'], reach) for f in t.frames[1:]) for t in result.traces]
    assert counted == traced and max(counted) > 20  # robots that all drive at the object meet there
    assert all(e.behaviour.grasp_frames == 0 for r in result.evaluations for e in r.episodes)


def test_obstruction_counts_the_robots_another_one_was_in_the_way_of():
    counts = {}
    for contact in ('block', 'shove'):
        for agents in (1, 4):
            ev = CollectiveEvaluator(agents, CollectiveParams(robot_contact=contact))
            try:
                episodes = ev.evaluate([FAST]).evaluations[0].episodes
            finally:
                ev.close()
            counts[contact, agents] = [e.behaviour.obstruction_frames for e in episodes]
    assert counts['block', 1] == counts['shove', 1] == [0] * 8  # alone, nothing is in the way
    assert all(n > 0 for n in counts['block', 4]) and all(n > 0 for n in counts['shove', 4])
    assert all(n <= 4 * 270 for n in counts['block', 4])


@pytest.mark.parametrize('agents', [2, 4])
def test_fingertips_that_close_on_the_object_from_two_sides_grasp_it_only_in_the_finger_frame(agents):
    """Fingertips moving SE in their own frames close on the middle from opposite sides; in the world frame never."""
    squeeze = BehaviorTable.from_function(HAND, lambda s: {'move': 1, 'direction': 7}).genome
    grasps = {}
    for frame in ('finger', 'world'):
        params = HandParams(direction_frame=frame, start_ring_radius=1.0)  # the object starts in the middle
        ev = HandEvaluator(agents, params)
        try:
            result = ev.evaluate([squeeze], episodes=[0, 3], record=True)
        finally:
            ev.close()
        grasps[frame] = [e.behaviour.grasp_frames for e in result.evaluations[0].episodes]
        for count, trace in zip(grasps[frame], result.traces, strict=True):
            # the frames a grasp was sensed in: two fingertips at the object, on opposite sides of it
            # (the states before each frame; within half a pixel, where a contact may carry no force yet)
            pinched = 0
            for f in trace.frames[:-1]:
                d = f['tips'] - f['object']
                near = np.nonzero(np.hypot(*d.T) <= params.fingertip_radius + params.object_radius + 0.5)[0]
                pinched += any(d[i] @ d[j] < 0 for i in near for j in near if i < j)
            assert count <= pinched <= count + 5
    assert min(grasps['finger']) > 10 and grasps['world'] == [0, 0]
