"""Run keys: made by keygen (owner-only, never overwritten unasked), loaded with one-line errors."""

from __future__ import annotations

import stat

import pytest

from conftest import run_cmd
from ebts_ga.run.key import KEY_BYTES, RunKeyError, key_id, key_path, load_key, write_new_key


def test_keygen_writes_an_owner_only_key_that_loads_and_refuses_to_overwrite_it(tmp_path, ros_env):
    path = tmp_path / 'run.key'
    done = run_cmd(['ros2', 'run', 'ebts_ga', 'keygen', str(path)], env=ros_env)
    assert done.returncode == 0, done.stderr
    key = load_key(str(path))
    assert key is not None and len(key) == KEY_BYTES
    assert f'wrote run key {key_id(key)} to {path}' in done.stdout
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    again = run_cmd(['ros2', 'run', 'ebts_ga', 'keygen', str(path)], env=ros_env)
    assert (again.returncode, again.stderr.count('\n')) == (1, 1) and 'pass --force' in again.stderr
    assert load_key(str(path)) == key
    path.chmod(0o644)
    forced = run_cmd(['ros2', 'run', 'ebts_ga', 'keygen', '--force', str(path)], env=ros_env)
    assert forced.returncode == 0 and load_key(str(path)) != key
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


@pytest.mark.parametrize(
    ('content', 'said'),
    [
        (None, 'cannot read key file'),
        ('abc\n', 'must hold 64 hex digits'),
        ('zz' * 32, 'must hold 64 hex digits'),
        ('00' * 31, 'must hold 64 hex digits'),
        (b'\xff' * 64, 'cannot read key file'),
    ],
)
def test_a_key_file_that_cannot_be_used_says_why(tmp_path, content, said):
    path = tmp_path / 'bad.key'
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    with pytest.raises(RunKeyError, match=said):
        load_key(str(path))


def test_the_parameter_wins_over_the_environment_and_neither_means_no_key(tmp_path, monkeypatch):
    monkeypatch.setenv('EBTS_AUTH_KEY_FILE', str(tmp_path / 'env.key'))
    assert key_path('') == str(tmp_path / 'env.key')
    assert key_path(str(tmp_path / 'param.key')) == str(tmp_path / 'param.key')
    monkeypatch.delenv('EBTS_AUTH_KEY_FILE')
    assert key_path('') == '' and load_key('') is None
    write_new_key(tmp_path / 'k')
    assert len(load_key(str(tmp_path / 'k')) or b'') == KEY_BYTES
