"""Pictures of an evaluation, and the quick local evolution."""

import json
import subprocess

import numpy as np
import pytest
from PIL import Image

from ebts_ga.child_processes import die_with_parent
from ebts_ga.core import COLLECTIVE, BehaviorTable, TableRecord, load_table, save_table


def test_render_writes_a_strip_and_a_gif_from_a_table(tmp_path):
    genome = np.random.default_rng(3).integers(0, 2, 128)
    table = save_table(tmp_path / 'demo.json', TableRecord(BehaviorTable(COLLECTIVE, genome), None, {}))
    result = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'render', str(table), '--episode', '2', '--output-dir', str(tmp_path / 'pics')],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    png, gif = tmp_path / 'pics' / 'demo_episode2.png', tmp_path / 'pics' / 'demo_episode2.gif'
    strip = Image.open(png)
    assert strip.width > 6 * strip.height  # a strip of 8 panels
    assert len(strip.convert('RGB').getcolors(maxcolors=1 << 20)) > 20  # something was drawn
    animation = Image.open(gif)
    assert animation.n_frames >= 80


def test_render_from_a_genome_and_bad_input(tmp_path):
    ok = subprocess.run(
        [
            'ros2',
            'run',
            'ebts_sim',
            'render',
            '--task',
            'collective',
            '--genome',
            '1' * 128,
            '--output-dir',
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert ok.returncode == 0 and (tmp_path / 'genome_episode0.png').is_file()
    bad = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'render', '--task', 'collective', '--genome', '12'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 1 and bad.stderr.strip().startswith('render: error:')
    assert 'Traceback' not in bad.stderr


SEEDS = (0, 1, 2)


def evolve_seeds(task: str, tmp_path, *args: str, timeout: float) -> dict[int, tuple[subprocess.Popen, str, str]]:
    """``ros2 run ebts_sim evolve`` of 30 generations for each seed, all at once (each is one process on one core)."""
    procs = {}
    for seed in SEEDS:
        argv = ['ros2', 'run', 'ebts_sim', 'evolve', '--task', task, '--agents', '2', '--generations', '30']
        argv += ['--seed', str(seed), '--output-dir', str(tmp_path / f'{task}{seed}'), *args]
        procs[seed] = subprocess.Popen(
            argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=die_with_parent
        )
    try:
        return {seed: (proc, *proc.communicate(timeout=timeout)) for seed, proc in procs.items()}
    finally:  # a hung one fails the test and takes no process along
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def test_thirty_generations_beat_the_initial_population(tmp_path):
    for seed, (proc, stdout, stderr) in evolve_seeds('collective', tmp_path, timeout=400).items():
        out = tmp_path / f'collective{seed}'
        assert proc.returncode == 0, stderr[-2000:]
        assert stdout.strip().splitlines()[-1] == str(out.resolve())
        history = [line.split(',') for line in (out / 'history.csv').read_text().splitlines()[1:]]
        assert len(history) == 30
        initial_best, final_best = float(history[0][1]), float(history[-1][1])
        assert final_best > initial_best, seed
        record = load_table(out / 'best_table.json', expect=COLLECTIVE)
        assert record.fitness == pytest.approx(final_best)
        assert record.provenance['seed'] == seed and record.row_usage is not None
        assert (out / 'fitness.png').stat().st_size > 5000 and (out / 'best_table.md').is_file()
        assert '%|' in stderr  # the progress bar was shown
        doc = json.loads((out / 'best_table.json').read_text())
        assert doc['provenance']['generation'] == 29


def test_render_draws_the_hand_task(tmp_path):
    genome = np.random.default_rng(4).integers(0, 2, 256)
    from ebts_ga.core import HAND

    table = save_table(tmp_path / 'hand.json', TableRecord(BehaviorTable(HAND, genome), None, {}))
    result = subprocess.run(
        ['ros2', 'run', 'ebts_sim', 'render', str(table), '--agents', '4', '--output-dir', str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    strip = Image.open(tmp_path / 'hand_episode0.png')
    assert strip.width > 6 * strip.height and len(strip.convert('RGB').getcolors(maxcolors=1 << 20)) > 20


def test_thirty_hand_generations_beat_the_initial_population(tmp_path):
    from ebts_ga.core import HAND

    for seed, (proc, _, stderr) in evolve_seeds('hand', tmp_path, '--no-progress', timeout=500).items():
        out = tmp_path / f'hand{seed}'
        assert proc.returncode == 0, stderr[-2000:]
        history = [line.split(',') for line in (out / 'history.csv').read_text().splitlines()[1:]]
        assert len(history) == 30 and float(history[-1][1]) > float(history[0][1]), seed
        assert load_table(out / 'best_table.json', expect=HAND).provenance['ga']['mutation_rate'] == 0.1
