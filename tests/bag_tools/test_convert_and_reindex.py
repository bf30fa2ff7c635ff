"""``bag reindex`` and ``bag convert`` as ``ros2 bag`` has them, read back by rosbags."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from conftest import run_cmd
from support.bags import rosbags_messages, write_run_bag
from support.errors import one_error_line

GENERATIONS, POPULATION = 5, 4


def bag(*args: object):
    return run_cmd(['ros2', 'run', 'ebts_ga', 'bag', *map(str, args)])


def metadata(directory: Path) -> dict:
    return yaml.safe_load((directory / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


@pytest.fixture(scope='module')
def run_dir(tmp_path_factory) -> Path:
    directory, _ = write_run_bag(tmp_path_factory.mktemp('runs'), generations=GENERATIONS, population=POPULATION)
    return directory


def test_reindex_rebuilds_the_metadata_the_writer_wrote_missing_or_wrong_and_counts_a_cut_file(run_dir, tmp_path):
    written = metadata(run_dir)
    copy = tmp_path / 'copy'
    shutil.copytree(run_dir, copy)
    (copy / 'metadata.yaml').unlink()
    result = run_cmd(['ros2', 'bag', 'reindex', str(copy)])  # as a ROS user types it (the fallback ros2)
    assert result.returncode == 0, result.stderr
    assert metadata(copy) == written
    assert [t for t, _, _ in rosbags_messages(copy)] == [t for t, _, _ in rosbags_messages(run_dir)]
    wrong = yaml.safe_load((copy / 'metadata.yaml').read_text())
    wrong['rosbag2_bagfile_information']['message_count'] = 1
    wrong['rosbag2_bagfile_information']['relative_file_paths'] = ['gone_0.mcap']
    (copy / 'metadata.yaml').write_text(yaml.safe_dump(wrong))
    assert bag('reindex', copy).returncode == 0
    assert metadata(copy) == written
    assert bag('check', copy).returncode == 0

    path = next(copy.glob('*.mcap'))
    with open(path, 'rb') as f:
        index = make_reader(f).get_summary().chunk_indexes
    data = path.read_bytes()
    path.write_bytes(data[: index[2].chunk_start_offset + index[2].chunk_length // 2])  # cut inside the third chunk
    result = bag('reindex', copy)
    assert result.returncode == 0, result.stderr
    assert 'read in part' in result.stdout
    kept = [t for _, t, _ in rosbags_messages(run_dir) if t <= index[1].message_end_time]
    rebuilt = metadata(copy)
    assert rebuilt['message_count'] == len(kept) < written['message_count']
    assert rebuilt['starting_time'] == written['starting_time']
    assert rebuilt['duration']['nanoseconds'] == max(kept) - min(kept)
    # a cut file has no rosbag2 record: the run's custom data comes from the old metadata.yaml
    assert rebuilt['custom_data'] == written['custom_data'] and 'ebts_run_id' in rebuilt['custom_data']
    assert sum(t['message_count'] for t in rebuilt['topics_with_message_count']) == len(kept)


def test_reindex_refuses_what_is_not_a_bag_directory_in_one_line(run_dir, tmp_path):
    for target in (tmp_path / 'nowhere', next(run_dir.glob('*.mcap')), tmp_path):
        result = bag('reindex', target)
        assert result.returncode == 1, result.stdout
        assert str(target) in one_error_line('bag', result)
    refused = bag('reindex', run_dir, '-s', 'sqlite3')
    assert refused.returncode == 2 and "storage 'sqlite3' is not supported" in refused.stderr


def options(tmp_path: Path, *bags: dict) -> Path:
    path = tmp_path / 'out.yaml'
    path.write_text(yaml.safe_dump({'output_bags': list(bags)}))
    return path


def test_convert_writes_each_output_bag_with_its_topics_and_time_window_byte_for_byte(run_dir, tmp_path):
    original = rosbags_messages(run_dir)
    times = sorted(t for _, t, _ in original)
    start, end = times[len(times) // 4], times[len(times) // 2]
    chosen = tmp_path / 'chosen'
    rest = tmp_path / 'rest'
    opts = options(
        tmp_path,
        {'uri': str(chosen), 'storage_id': 'mcap', 'topics': ['/ebts/individuals', '/ebts/best_table']},
        {'uri': str(rest), 'all_topics': True, 'exclude_topics': ['/ebts/individuals'], 'start_time_ns': start,
         'end_time_ns': end},
    )  # fmt: skip
    result = run_cmd(['ros2', 'bag', 'convert', '-i', str(run_dir), '-o', str(opts)])
    assert result.returncode == 0, result.stderr
    assert rosbags_messages(chosen) == [m for m in original if m[0] in {'/ebts/individuals', '/ebts/best_table'}]
    expected = [m for m in original if m[0] != '/ebts/individuals' and start <= m[1] <= end]
    assert expected and rosbags_messages(rest) == expected
    assert bag('check', chosen).returncode == 0 and bag('check', rest).returncode == 0


@pytest.mark.parametrize(
    ('entry', 'says'),
    [
        ({'all_topics': True, 'max_bagfile_size': 1000}, 'max_bagfile_size: not supported'),
        ({'all_topics': True, 'storage_id': 'sqlite3'}, "storage_id 'sqlite3' is not supported"),
        ({'all_topics': False}, 'selects no topics'),
        ({'topics': ['/no/such/topic']}, 'the bag has no topic /no/such/topic'),
        ({'all_topics': True, 'start_time_ns': 'soon'}, 'start_time_ns must be an integer'),
    ],
    ids=['unknown-key', 'other-storage', 'no-topics', 'unknown-topic', 'bad-time'],
)
def test_convert_refuses_what_it_cannot_honour_before_writing_any_output(run_dir, tmp_path, entry, says):
    good = tmp_path / 'good'
    bad = tmp_path / 'bad'
    opts = options(tmp_path, {'uri': str(good), 'all_topics': True}, {'uri': str(bad), **entry})
    result = bag('convert', '-i', run_dir, '-o', opts)
    assert result.returncode == 1, result.stdout
    assert says in one_error_line('bag', result)
    assert not good.exists() and not bad.exists()
