"""Physics fingerprints: equal for equal physics, different for a barely different one."""

from __future__ import annotations

import re

from ebts_ga.run.config import resolve_run_config
from ebts_ga.run.store import RunStore
from ebts_sim.evaluators import make_evaluator
from ebts_sim.physics_fingerprint import physics_fingerprint


def fingerprint(task: str, agents: int, **params) -> str:
    evaluator = make_evaluator(task, agents, params)
    try:
        return physics_fingerprint(evaluator)
    finally:
        evaluator.close()


def test_equal_physics_give_equal_fingerprints_and_a_slightly_heavier_object_another():
    first, again = fingerprint('collective', 2), fingerprint('collective', 2)
    assert first == again
    versions = r'pybullet [^,]+, numpy [^,]+, numba [^,]+, python [0-9.]+, glibc [0-9.]+, baseline libm'
    assert re.fullmatch(r'[0-9a-f]{16} \(' + versions + r'\)', first)  # the suite runs as workers do
    heavier = fingerprint('collective', 2, object_mass=0.5001)  # the canary that pushes the object shows it
    slower = fingerprint('collective', 2, object_damping=0.9899)
    assert len({first, heavier, slower}) == 3
    assert fingerprint('hand', 2) != fingerprint('hand', 2, object_mass=0.3001)


def test_a_resumed_run_keeps_the_fingerprint_it_adopted(tmp_path):
    config = resolve_run_config(task='collective', agents=2, generations=2, seed=1, run_id='fp')
    store = RunStore.create(tmp_path, config)
    assert store.physics() is None
    store.adopt_physics('0123456789abcdef (pybullet x, numpy y, python z)', 'w1')
    store.bag.close()
    store.lock.release()
    assert RunStore.resume(tmp_path / 'fp').physics() == '0123456789abcdef (pybullet x, numpy y, python z)'
