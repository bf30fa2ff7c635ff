"""``bag info|check|export|filter`` on intact, cut, damaged and foreign bags; no verb changes its input."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap.writer import Writer
from rosbags.highlevel import AnyReader

from conftest import run_cmd
from support.bags import rosbags_messages, write_run_bag
from support.errors import one_error_line

GENERATIONS, POPULATION = 5, 4


def bag(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return run_cmd(['ros2', 'run', 'ebts_ga', 'bag', *map(str, args)], timeout=timeout)


def fingerprint(path: Path) -> dict[str, str]:
    files = [path] if path.is_file() else sorted(p for p in path.rglob('*') if p.is_file())
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


@pytest.fixture(scope='module')
def run_dir(tmp_path_factory) -> Path:
    directory, _ = write_run_bag(tmp_path_factory.mktemp('runs'), generations=GENERATIONS, population=POPULATION)
    return directory


def mcap_file(directory: Path) -> Path:
    return next(directory.glob('*.mcap'))


def chunks(path: Path):
    with open(path, 'rb') as f:
        return make_reader(f).get_summary().chunk_indexes


def test_info_shows_the_bag_and_the_run(run_dir):
    before = fingerprint(run_dir)
    result = bag('info', run_dir)
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert 'Topic: /ebts/individuals' in text and f'Count: {GENERATIONS * POPULATION} ' in text
    assert f'Generations:       0..{GENERATIONS - 1} recorded ({GENERATIONS} of {GENERATIONS} planned)' in text
    summary = json.loads(bag('info', run_dir, '--json').stdout)
    counts = {t['name']: t['count'] for t in summary['topics']}
    theirs: dict[str, int] = {}
    for topic, _, _ in rosbags_messages(run_dir):
        theirs[topic] = theirs.get(topic, 0) + 1
    assert counts == theirs
    run = summary['run']
    stats = [
        json.loads(line)
        for line in bag(
            'export', run_dir, '--topic', '/ebts/generation_stats', '--format', 'ndjson'
        ).stdout.splitlines()
    ]
    best = max(stats, key=lambda s: s['best'])
    assert (run['best_fitness'], run['best_generation']) == (best['best'], best['generation'])
    assert run['evaluations'] == GENERATIONS * POPULATION
    assert run['workers'] == {'w0': {'JOINED': 1}, 'w1': {'JOINED': 1}}
    assert summary['state'] == {'complete': True}
    assert fingerprint(run_dir) == before


def test_export_gives_one_csv_row_per_generation_with_flat_columns(run_dir):
    result = bag('export', run_dir, '--topic', '/ebts/generation_stats', '--format', 'csv')
    rows = list(csv.DictReader(io.StringIO(result.stdout)))
    assert [int(r['generation']) for r in rows] == list(range(GENERATIONS))
    assert list(rows[0])[:3] == ['log_time_ns', 'time_s', 'run_id']
    with AnyReader([run_dir]) as reader:
        want = [
            reader.deserialize(raw, c.msgtype).mean
            for c, _, raw in reader.messages()
            if c.topic == '/ebts/generation_stats'
        ]
    assert [float(r['mean']) for r in rows] == want  # every digit kept
    individuals = bag('export', run_dir, '--topic', '/ebts/individuals', '--format', 'csv').stdout
    first = next(csv.DictReader(io.StringIO(individuals)))
    assert len(json.loads(first['bits'])) == 128 and len(json.loads(first['episodes'])) == 8
    ndjson = bag(
        'export', run_dir, '--topic', '/ebts/best_table', '--format', 'ndjson', '--start', '0.05', '--end', '0.12'
    )
    times = [json.loads(line)['time_s'] for line in ndjson.stdout.splitlines()]
    assert times and all(0.05 <= t <= 0.12 for t in times)


def test_filter_cuts_generations_topics_and_time_into_a_valid_bag(run_dir, tmp_path):
    out = tmp_path / 'cut'
    result = bag('filter', run_dir, out, '--generations', '1:2', '--exclude-topics', '/ebts/worker_events')
    assert result.returncode == 0, result.stderr
    kept = rosbags_messages(out)
    topics = {t for t, _, _ in kept}
    assert topics == {'/ebts/run_info', '/ebts/individuals', '/ebts/generation_stats', '/ebts/best_table'}
    with AnyReader([out]) as reader:
        generations = {
            reader.deserialize(raw, c.msgtype).generation
            for c, _, raw in reader.messages()
            if c.topic != '/ebts/run_info'
        }
    assert generations == {1, 2}
    original = {(t, ts): raw for t, ts, raw in rosbags_messages(run_dir)}
    assert all(original[(t, ts)] == raw for t, ts, raw in kept)  # byte for byte
    assert bag('check', out).returncode == 0
    timed = tmp_path / 'timed'
    assert bag('filter', run_dir, timed, '--topics', '/ebts/individuals', '--end', '0.1').returncode == 0
    times = [ts for _, ts, _ in rosbags_messages(timed)]
    assert times and max(times) - min(t for _, t, _ in rosbags_messages(run_dir)) <= 100_000_000
    refused = bag('filter', run_dir, run_dir)
    assert refused.returncode == 1 and 'must not be the input' in one_error_line('bag', refused)


def test_check_passes_an_intact_bag(run_dir):
    result = bag('check', run_dir)
    assert result.returncode == 0, result.stdout
    assert f'0 problems; {GENERATIONS * POPULATION + 3 + 2 * GENERATIONS} messages readable' in result.stdout


def damaged_copy(run_dir: Path, tmp_path: Path, damage) -> tuple[Path, set[int]]:
    """A copy of the run with its MCAP file damaged; returns it and the log times that stay readable."""
    copy = tmp_path / 'damaged'
    shutil.copytree(run_dir, copy)
    path = mcap_file(copy)
    index = chunks(path)
    data = bytearray(path.read_bytes())
    lost = damage(data, index)
    path.write_bytes(bytes(data))
    times = {t for _, t, _ in rosbags_messages(run_dir)}
    return copy, {t for t in times if not lost(t)}


def readable_after_recovery(damaged: Path, tmp_path: Path) -> set[int]:
    out = tmp_path / 'recovered'
    before = fingerprint(damaged)
    result = bag('check', damaged, '--recover', out)
    assert result.returncode == 3, result.stdout + result.stderr
    assert fingerprint(damaged) == before  # never touches the input
    assert bag('check', out).returncode == 0
    return {t for _, t, _ in rosbags_messages(out)}


def test_a_file_cut_in_the_middle_of_a_chunk_recovers_every_complete_chunk(run_dir, tmp_path):
    def cut(data: bytearray, index):
        third = index[2]
        del data[third.chunk_start_offset + third.chunk_length // 2 :]
        return lambda t: t > index[1].message_end_time

    damaged, readable = damaged_copy(run_dir, tmp_path, cut)
    info = bag('info', damaged)
    assert info.returncode == 0 and 'cut or damaged' in info.stdout
    assert readable_after_recovery(damaged, tmp_path) == readable


def test_a_flipped_byte_in_a_compressed_chunk_loses_that_chunk_only(run_dir, tmp_path):
    def flip(data: bytearray, index):
        second = index[1]
        assert second.compression == 'zstd'
        data[second.chunk_start_offset + second.chunk_length - 30] ^= 0x5A
        return lambda t: second.message_start_time <= t <= second.message_end_time

    damaged, readable = damaged_copy(run_dir, tmp_path, flip)
    check = bag('check', damaged)
    assert check.returncode == 3 and 'chunk' in check.stdout
    assert readable_after_recovery(damaged, tmp_path) == readable


@pytest.mark.parametrize('content', [b'', b'NOT-MCAP' * 64], ids=['zero-byte', 'wrong-magic'])
def test_files_that_are_not_mcap_get_one_line_and_status_1_from_every_verb(tmp_path, content):
    path = tmp_path / 'broken.mcap'
    path.write_bytes(content)
    for args in (['info', path], ['check', path], ['export', path, '--topic', '/x'], ['filter', path, tmp_path / 'o']):
        result = bag(*args)
        assert result.returncode == 1, (args, result.stdout)
        assert 'nothing usable' in one_error_line('bag', result)
    assert path.read_bytes() == content


def test_a_missing_or_stale_metadata_yaml_is_named_and_the_files_still_read(run_dir, tmp_path):
    missing = tmp_path / 'missing'
    shutil.copytree(run_dir, missing)
    (missing / 'metadata.yaml').unlink()
    info = bag('info', missing)
    assert info.returncode == 0 and 'metadata.yaml is missing' in info.stdout
    check = bag('check', missing)
    assert check.returncode == 3 and 'problem: metadata.yaml is missing' in check.stdout
    stale = tmp_path / 'stale'
    shutil.copytree(run_dir, stale)
    meta = yaml.safe_load((stale / 'metadata.yaml').read_text())
    meta['rosbag2_bagfile_information']['files'][0]['message_count'] -= 3
    (stale / 'metadata.yaml').write_text(yaml.safe_dump(meta))
    check = bag('check', stale)
    assert check.returncode == 3 and 'metadata.yaml says' in check.stdout
    garbage = tmp_path / 'garbage'
    shutil.copytree(run_dir, garbage)
    (garbage / 'metadata.yaml').write_text('{{{ not yaml')
    assert bag('check', garbage).returncode == 3
    assert bag('info', garbage).returncode == 0


def test_a_bag_of_another_program_with_unknown_schemas(tmp_path):
    path = tmp_path / 'foreign.mcap'
    with open(path, 'wb') as f:
        writer = Writer(f)
        writer.start(profile='', library='someone else')
        proto = writer.register_schema('foo.Bar', 'protobuf', b'\x0a\x03Bar')
        plain = writer.register_schema('Baz', 'jsonschema', b'{}')
        c1 = writer.register_channel('/proto', 'protobuf', proto)
        c2 = writer.register_channel('/json', 'json', plain)
        for i in range(5):
            writer.add_message(c1, log_time=i, data=b'\x08' + bytes([i]), publish_time=i)
            writer.add_message(c2, log_time=i, data=json.dumps({'i': i, 'nested': {'x': i}}).encode(), publish_time=i)
        writer.finish()
    before = path.read_bytes()
    info = bag('info', path)
    assert info.returncode == 0 and 'Topic: /proto' in info.stdout and 'Count: 5' in info.stdout
    check = bag('check', path)
    assert check.returncode == 3 and '5 of 5 messages on /proto do not decode' in check.stdout
    refused = bag('export', path, '--topic', '/proto')
    assert refused.returncode == 1 and 'cannot be decoded here' in one_error_line('bag', refused)
    rows = list(csv.DictReader(io.StringIO(bag('export', path, '--topic', '/json').stdout)))
    assert [r['nested.x'] for r in rows] == ['0', '1', '2', '3', '4']
    out = tmp_path / 'copy'
    assert bag('check', path, '--recover', out).returncode == 3
    assert bag('info', out, '--json').returncode == 0
    assert path.read_bytes() == before


def test_the_verbs_but_play_run_without_rclpy(run_dir, tmp_path):
    script = (
        'import sys; sys.modules["rclpy"] = None\n'  # any import of rclpy fails
        'from ebts_ga.bag_tools.cli import main\n'
        f'assert main(["info", "{run_dir}"]) == 0\n'
        f'assert main(["check", "{run_dir}"]) == 0\n'
        f'assert main(["export", "{run_dir}", "--topic", "/ebts/individuals", "-o", "{tmp_path}/x.csv"]) == 0\n'
        f'assert main(["filter", "{run_dir}", "{tmp_path}/f", "--generations", "0:0"]) == 0\n'
        'assert "rclpy" not in [m for m in sys.modules if sys.modules[m] is not None]\n'
    )
    result = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr


def test_info_prints_jazzys_layout_line_for_line_then_the_run(run_dir):
    """rosbag2_py's format_bag_metadata: fields padded to column 20, topics without rates, the service lines."""
    text = bag('info', run_dir).stdout
    with AnyReader([run_dir]) as reader:
        counts = {c.topic: 0 for c in reader.connections}
        for c, _, _ in reader.messages():
            counts[c.topic] += 1
        types = {c.topic: c.msgtype for c in reader.connections}
        start = reader.start_time
    lines = text.split('\n')
    assert lines[0] == '' and lines[1] == f'Files:             {mcap_file(run_dir).name}'
    assert [line[:19] for line in lines[2:10]] == [
        f'{label + ":":<19}'
        for label in (
            'Bag size',
            'Storage id',
            'ROS Distro',
            'Duration',
            'Start',
            'End',
            'Messages',
            'Topic information',
        )
    ]
    assert lines[3] == 'Storage id:        mcap' and lines[4] == 'ROS Distro:        jazzy'
    assert lines[8] == f'Messages:          {sum(counts.values())}'
    topics = [line[19:] for line in lines[9 : 9 + len(counts)]]
    assert topics == [
        f'Topic: {t} | Type: {types[t]} | Count: {n} | Serialization Format: cdr' for t, n in counts.items()
    ]
    assert lines[9 + len(counts) : 11 + len(counts)] == ['Service:           0', 'Service information: ']
    seconds, rest = divmod(start, 10**9)
    assert lines[6].endswith(f' ({seconds}.{rest:09d})')
    assert 'Generations:       0..' in text  # the EBTS view follows
    names = bag('info', run_dir, '-t').stdout.splitlines()
    assert names == list(counts)
    assert bag('info', run_dir, '-s', 'mcap', '-v').stdout == text
    refused = bag('info', run_dir, '-s', 'sqlite3')
    assert refused.returncode == 2 and "storage 'sqlite3' is not supported" in refused.stderr


def test_the_fallback_ros2_answers_bag_info_and_play_with_these_tools(run_dir):
    via_ros2 = run_cmd(['ros2', 'bag', 'info', str(run_dir)])
    assert via_ros2.returncode == 0 and via_ros2.stdout == bag('info', run_dir).stdout
    unknown = run_cmd(['ros2', 'bag', 'record', '-a'])
    assert unknown.returncode == 2 and 'invalid choice' in unknown.stderr


def test_recover_drops_messages_that_do_not_fit_their_definition_and_keeps_the_rest(tmp_path):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from ebts_ga.recording.bag_writer import BagWriter

    good = serialize_message(String(data='hello'))
    with BagWriter(tmp_path / 'bad', 'bad', canonical=False) as writer:  # a writer that cut one message short
        writer.add_topic('/s', 'std_msgs/msg/String')
        for stamp, data in ((1, good), (2, good[:6]), (3, good)):
            writer.write_serialized('/s', data, stamp)
    check = bag('check', tmp_path / 'bad', '--recover', tmp_path / 'out')
    assert check.returncode == 3 and '1 of 3 messages on /s do not decode' in check.stdout
    assert [t for _, t, _ in rosbags_messages(tmp_path / 'out')] == [1, 3]
    assert bag('check', tmp_path / 'out').returncode == 0
