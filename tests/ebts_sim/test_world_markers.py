"""The live world drawn as markers: every part there, sensors lit by their bits."""

import numpy as np
from builtin_interfaces.msg import Time

from ebts_sim.live_arena import LiveArena
from ebts_sim.world_markers import GREY, RED, world_markers


def test_collective_markers_light_each_ir_ray_by_its_bit():
    arena = LiveArena('collective', 2)
    try:
        arena.reset(0)
        frame = arena.sense()
        bits = np.array([[1, 0, 1, 0, 1], [0, 1, 0, 1, 0]], dtype=np.uint8)  # any bits: the colours follow them
        markers = world_markers('collective', arena.evaluator.params, frame.state, bits, Time(sec=3))
        by_ns = {m.ns: m for m in markers.markers}
        assert {'goal', 'object', 'walls', 'robots', 'ir', 'photo'} <= set(by_ns)
        assert all(m.header.frame_id == 'world' and m.header.stamp.sec == 3 for m in markers.markers)
        rays = by_ns['ir']
        colours = [(c.r, c.g, c.b) for c in rays.colors[::2]]  # one colour per ray (2 points each)
        assert colours == [RED if b else GREY for b in bits[:, :3].ravel()]
        assert sum(1 for m in markers.markers if m.ns == 'robots') == 2
    finally:
        arena.close()


def test_hand_markers_draw_fingers_and_three_tactile_elements_each():
    arena = LiveArena('hand', 4)
    try:
        arena.reset(2)
        frame = arena.sense()
        markers = world_markers('hand', arena.evaluator.params, frame.state, frame.bits, Time())
        assert sum(1 for m in markers.markers if m.ns == 'fingers') == 4
        assert sum(1 for m in markers.markers if m.ns == 'tactile') == 12
    finally:
        arena.close()
