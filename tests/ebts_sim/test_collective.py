"""The collective transport task: physics and sensing checks, fitness, determinism."""

import math
import subprocess
import sys

import numpy as np
import pytest

from ebts_ga.core import COLLECTIVE, BehaviorTable, get_task, portable_math
from ebts_ga.core.tasks.collective import CollectiveParams
from ebts_sim.collective import CollectiveEvaluator
from ebts_sim.collective.evaluator import REACH_MARGIN_PX
from ebts_sim.collective.world import ArenaWorld

STOP = np.zeros(128, dtype=np.uint8)
FAST = np.ones(128, dtype=np.uint8)


def braitenberg() -> np.ndarray:
    """Crossed wiring: light on the left speeds the right wheel (turns towards it)."""

    def rule(s):
        return {'left_wheel': 3 if s['photo_right'] else 1, 'right_wheel': 3 if s['photo_left'] else 1}

    return BehaviorTable.from_function(COLLECTIVE, rule).genome


@pytest.fixture(scope='module')
def evaluator():
    ev = CollectiveEvaluator(2)
    yield ev
    ev.close()


def test_params_defaults_and_layout():
    p = CollectiveParams()
    assert p.scoring.frames == 270 and p.goal_count == 8
    goals = [p.goal(e) for e in range(8)]
    assert all(math.isclose(math.hypot(*g), 250.0) for g in goals)
    poses = p.start_poses(4)
    assert [(x, y) for x, y, _ in poses] == [(-330, 330), (-330, -330), (330, 330), (330, -330)]
    for x, y, h in poses:  # facing the centre
        assert math.isclose(math.cos(h), -x / math.hypot(x, y)) and math.isclose(math.sin(h), -y / math.hypot(x, y))
    with pytest.raises(ValueError):
        p.start_poses(9)
    with pytest.raises(ValueError, match='unknown CollectiveParams parameters'):
        CollectiveParams.from_dict({'robot_radius': 20, 'warp_drive': 1})
    assert CollectiveParams.from_dict(p.to_dict()) == p


def test_start_spots_put_robots_where_asked_and_the_simulation_starts_there():
    diagonal = CollectiveParams.from_dict({'start_spots': [1, 4]})  # as a task_params override gives it
    assert [(x, y) for x, y, _ in diagonal.start_poses(2)] == [(-330, 330), (330, -330)]
    ev = CollectiveEvaluator(2, diagonal)
    try:
        first = ev.evaluate([FAST], episodes=[0], record=True).traces[0].frames[0]['robots']
    finally:
        ev.close()
    assert np.allclose(first, [(-330, 330), (330, -330)])
    for bad, message in [
        ([1, 9], 'start_spots must be spot numbers 1..8'),
        ([2, 2], 'must not repeat a spot'),
        ([1.5], 'must be spot numbers'),
    ]:
        with pytest.raises(ValueError, match=message):
            CollectiveParams.from_dict({'start_spots': bad})
    with pytest.raises(ValueError, match='start_spots names 3 spots for 2 robots'):
        get_task('collective').checked_params(2, {'start_spots': [1, 2, 3]})


def test_all_stop_scores_exactly_the_undisturbed_e1(evaluator):
    ev = evaluator.evaluate([STOP]).evaluations[0]
    p = evaluator.params
    undisturbed = [p.scoring.k1 / portable_math.hypot(*p.goal(e)) for e in range(8)]  # object left at the origin
    assert [e.e1 for e in ev.episodes] == undisturbed
    assert all(e.e2 == 0.0 and e.delivery_frame is None for e in ev.episodes)
    assert ev.fitness == sum(undisturbed) and ev.fitness == pytest.approx(32.0)


def test_both_wheels_fast_goes_straight(evaluator):
    trace = evaluator.evaluate([FAST], episodes=[0], record=True).traces[0]
    p = evaluator.params
    starts = np.array([(x, y) for x, y, _ in p.start_poses(2)])
    headings = np.array([h for _, _, h in p.start_poses(2)])
    # until they meet the object (about 467 - 50 px away, at 6 px/frame) they drive a straight line
    for frame in range(1, 60):
        snap = trace.frames[frame]
        want = starts + 6.0 * frame * np.stack([np.cos(headings), np.sin(headings)], axis=1)
        assert np.allclose(snap['robots'], want, atol=1e-6)
        assert np.allclose(snap['heading'], headings)
    # and then they push it: the object has moved
    assert np.hypot(*trace.frames[-1]['object']) > 1.0


def test_light_seeking_table_reaches_the_object(evaluator):
    p = evaluator.params
    result = evaluator.evaluate([braitenberg()], episodes=[0, 3], record=True)
    for trace in result.traces:
        gaps = [min(np.hypot(*(f['robots'][k] - f['object'])) for f in trace.frames) for k in range(2)]
        assert max(gaps) <= p.robot_radius + p.object_radius + 1.0


def test_ir_sees_walls_robots_and_object_never_itself():
    ev = CollectiveEvaluator(2)
    p = ev.params
    ev._begin([0])
    # robot 1 facing a wall 30 px beyond its rim, robot 2 far from everything
    # (positions go into the evaluator's arrays: the robots', the object's and the goal's are views of one)
    ev._pos[:] = [[complex(-p.field_half_size + p.robot_radius + 50, 0), complex(0, 200)]]
    ev._heading = np.array([[math.pi, 0.0]])
    ev.world.reset_arena(0, np.array([[ev._pos[0, 0].real, 0], [0, 200]]), (0.0, 0.0))
    ev._obj[:] = 0j
    bits = ev._sense()[0]
    assert list(bits[0, :3]) == [1, 0, 0] and ev.last_ir_range[0, 0, 0] == pytest.approx(50, abs=1.0)
    assert list(bits[1, :3]) == [0, 0, 0]
    assert np.all(ev.last_ir_range[0, 1] == p.ir_range)
    # put robot 2 just in front of robot 1's +45 deg ray instead: the robot is seen
    ahead = ev._pos[0, 0] + 50 * np.exp(1j * (math.pi + math.radians(45)))
    ev._pos[0, 1] = ahead
    ev.world.reset_arena(0, np.array([[ev._pos[0, 0].real, 0], [ahead.real, ahead.imag]]), (0.0, 0.0))
    assert ev._sense()[0, 0, 1] == 1
    # and the object 30 px beyond robot 2's rim, straight ahead: its front ray sees it, the others do not
    ev._pos[0, 1] = complex(-p.object_radius - 30 - p.robot_radius, 0)
    ev._heading = np.array([[math.pi, 0.0]])
    ev.world.reset_arena(0, np.array([[ev._pos[0, 0].real, 0], [ev._pos[0, 1].real, 0]]), (0.0, 0.0))
    bits = ev._sense()[0]
    assert list(bits[1, :3]) == [1, 0, 0] and ev.last_ir_range[0, 1, 0] == pytest.approx(30, abs=1.0)
    assert np.all(ev.last_ir_range[0, 1, 1:] == p.ir_range)
    ev.close()


def test_photo_cannot_tell_object_from_goal():
    ev = CollectiveEvaluator(1)
    ev._begin([0])
    ev._pos[:] = -200  # object at the origin is 200 px ahead
    ev._heading = np.array([[0.0]])
    ev.world.reset_arena(0, np.array([[-200.0, 0.0]]), (0.0, 0.0))
    both = ev._sense()[0, 0, 3:]
    assert list(both) == [1, 1]
    ev._heading = np.array([[math.pi]])  # facing away: the goal (+x) and object are behind
    assert list(ev._sense()[0, 0, 3:]) == [0, 0]
    ev._heading = np.array([[math.radians(-60)]])  # object and goal now on the left only
    assert list(ev._sense()[0, 0, 3:]) == [1, 0]
    ev.close()


def test_object_stops_when_nobody_pushes(evaluator):
    result = evaluator.evaluate([FAST], episodes=[1], record=True)
    objects = np.array([f['object'] for f in result.traces[0].frames])
    steps = np.hypot(*np.diff(objects, axis=0).T)
    assert steps.max() > 1.0  # it was pushed
    robots = np.array([f['robots'] for f in result.traces[0].frames])
    # frames where no robot is within touching distance for 40 frames: the object is at rest
    touching = (np.hypot(*(robots - objects[:, None, :]).transpose(2, 0, 1)) <= 51).any(axis=1)
    quiet = [i for i in range(40, len(steps)) if not touching[i - 40 : i + 1].any()]
    assert len(quiet) >= 20  # here the robots leave it alone for its last 60 frames or so
    assert steps[quiet].max() < 0.05


def random_genomes(count, seed):
    return np.random.default_rng(seed).integers(0, 2, (count, 128), dtype=np.uint8)


@pytest.fixture(scope='module')
def reference():
    """Genomes that move the object (so contacts happen), and their fitness from a fresh evaluator."""
    ev = CollectiveEvaluator(2)
    pool = np.concatenate([random_genomes(12, 5), braitenberg()[None], FAST[None]])
    results = ev.evaluate(pool).evaluations
    moving = [i for i, r in enumerate(results) if r.fitness != 32.0]
    assert len(moving) >= 4
    ev.close()
    return pool[moving[:4]], [results[i] for i in moving[:4]]


def test_identical_alone_and_in_a_batch(reference):
    genomes, want = reference
    ev = CollectiveEvaluator(2)
    alone = [ev.evaluate([g]).evaluations[0] for g in genomes]
    assert alone == want
    mixed = np.concatenate([random_genomes(3, 9), genomes[::-1]])
    assert ev.evaluate(mixed).evaluations[3:] == want[::-1]
    ev.close()


def test_identical_after_other_evaluations_and_for_episode_subsets(reference):
    genomes, want = reference
    ev = CollectiveEvaluator(2)
    ev.evaluate(random_genomes(20, 11))  # leave the world in some other state
    assert ev.evaluate(genomes).evaluations == want
    part = ev.evaluate(genomes[:1], episodes=[5, 2]).evaluations[0].episodes
    assert part == tuple(e for e in want[0].episodes if e.episode in (2, 5))
    ev.close()


def test_identical_in_another_process(reference):
    genomes, want = reference
    code = (
        'import sys, numpy as np; from ebts_sim.collective import CollectiveEvaluator; '
        'g = np.array([[int(c) for c in line] for line in sys.argv[1:]], dtype=np.uint8); '
        'print(" ".join(e.fitness.hex() for e in CollectiveEvaluator(2).evaluate(g).evaluations))'
    )
    args = [''.join(map(str, g)) for g in genomes]
    out = subprocess.run([sys.executable, '-c', code, *args], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    got = out.stdout.strip().splitlines()[-1].split()
    assert got == [w.fitness.hex() for w in want]


def test_bad_genomes_are_rejected_before_simulating(evaluator):
    with pytest.raises(ValueError, match='128 bits'):
        evaluator.evaluate([np.zeros(64, dtype=np.uint8)])
    with pytest.raises(ValueError, match='not 0 or 1'):
        evaluator.evaluate([np.full(128, 2)])
    with pytest.raises(ValueError, match='episode'):
        evaluator.evaluate([STOP], episodes=[8])


@pytest.mark.parametrize('agents', [1, 4, 8])
def test_any_agent_count_up_to_eight_runs(agents):
    ev = CollectiveEvaluator(agents)
    result = ev.evaluate([FAST, STOP], episodes=[0])
    assert result.evaluations[1].fitness == ev.params.scoring.k1 / 250.0
    assert result.row_usage.shape == (2, 32) and result.row_usage[0].sum() == agents * 270
    ev.close()


def test_world_arenas_are_far_apart_in_z():
    world = ArenaWorld(CollectiveParams(), 2)
    world.ensure_arenas(3)
    assert world.arenas == 3 and world.layer_z(1) - world.layer_z(0) >= 2.0
    world.close()


class EveryRay(CollectiveEvaluator):
    """Casts every ray, as if each could hit something."""

    cast_every_ray = True


class CountingLeftOut(CollectiveEvaluator):
    """Counts the rays the evaluator leaves out, and those of robots that something is within reach of."""

    left_out = 0
    rays = 0
    left_out_near = 0  # of robots within IR reach (plus the margin) of a wall, a robot or the object
    rays_near = 0

    def _sense(self) -> np.ndarray:
        bits = super()._sense()
        cast = self._cast.reshape(*self._pos.shape, -1)  # (A, k, rays): the rays this frame cast
        self.left_out += int((~cast).sum())
        self.rays += cast.size
        p, pos = self.params, self._pos
        reach = p.robot_radius + p.ir_range + REACH_MARGIN_PX
        apart = np.abs(pos[:, :, None] - self._bodies[:, None, : self.agents + 1])
        apart[:, np.arange(self.agents), np.arange(self.agents)] = np.inf
        bodies = np.array([p.robot_radius] * self.agents + [p.object_radius])
        near = (np.maximum(np.abs(pos.real), np.abs(pos.imag)) > p.field_half_size - reach) | (
            apart < reach + bodies
        ).any(axis=-1)
        self.left_out_near += int((~cast[near]).sum())
        self.rays_near += cast[near].size
        return bits


@pytest.mark.parametrize('agents', [2, 4])
def test_rays_left_out_for_robots_with_nothing_in_reach_change_no_bit(agents):
    """The evaluator casts only the IR rays that could hit a wall or a sphere, even of a robot with something near."""
    rng = np.random.default_rng(agents)
    genomes = np.concatenate(
        [rng.integers(0, 2, size=(6, 128)), (rng.random((4, 128)) < 0.8), [FAST, braitenberg()]]
    ).astype(np.uint8)
    culled, every_ray = CountingLeftOut(agents), EveryRay(agents)
    try:
        a, b = culled.evaluate(genomes), every_ray.evaluate(genomes)
    finally:
        culled.close()
        every_ray.close()
    assert culled.left_out > 0.5 * culled.rays  # most rays are not cast
    assert culled.left_out_near > 0.3 * culled.rays_near  # nor many of the robots that have something within reach
    for x, y in zip(a.evaluations, b.evaluations, strict=True):
        assert x.fitness == y.fitness and x.episodes == y.episodes
    assert np.array_equal(a.row_usage, b.row_usage)
