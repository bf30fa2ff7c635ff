"""A tool whose output does not fit on its disk ends with one line naming the file, and leaves its input alone.

(The coordinator on a full disk: tests/distributed/test_run_directory.py.)
"""

from __future__ import annotations

import hashlib
import subprocess

import pytest

from conftest import run_cmd
from support.bags import write_run_bag
from support.errors import one_error_line


@pytest.fixture
def small_disk(tmp_path):
    """A 16 KiB tmpfs: room for a metadata.yaml, not for a paper run's export or filtered bag."""
    mount = tmp_path / 'small'
    mount.mkdir()
    subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=16k', 'tmpfs', str(mount)], check=True)
    yield mount
    subprocess.run(['umount', '-l', str(mount)], check=True)


def digest(directory) -> str:
    h = hashlib.sha256()
    for path in sorted(p for p in directory.rglob('*') if p.is_file()):
        h.update(path.name.encode() + path.read_bytes())
    return h.hexdigest()


@pytest.mark.parametrize(
    'verb,out',
    [
        (['filter'], ['filtered']),
        (['export', '--topic', '/ebts/individuals', '--format', 'ndjson', '-o'], ['rows.ndjson']),
    ],
)
def test_bag_filter_and_export_on_a_full_disk_give_one_line_and_leave_the_bag_whole(tmp_path, small_disk, verb, out):
    run_dir, _ = write_run_bag(tmp_path / 'runs', generations=12, population=10)
    before = digest(run_dir)
    target = small_disk / out[0]
    result = run_cmd(['ros2', 'run', 'ebts_ga', 'bag', verb[0], str(run_dir), *verb[1:], str(target)])
    assert result.returncode == 1, result.stderr
    line = one_error_line('bag', result)
    assert line.startswith(f'bag: error: cannot write {target}') and line.endswith(': No space left on device'), line
    assert digest(run_dir) == before


def test_evolve_on_a_full_disk_gives_one_line_naming_the_file(small_disk):
    out = small_disk / 'evolved'
    result = run_cmd(
        ['ros2', 'run', 'ebts_sim', 'evolve', '--generations', '2', '--population', '4', '--no-progress']
        + ['--output-dir', str(out)],
        timeout=120,
    )
    assert result.returncode == 1, result.stderr
    line = one_error_line('evolve', result)
    assert line.startswith(f'evolve: error: cannot write {out}/') and line.endswith(': No space left on device'), line
