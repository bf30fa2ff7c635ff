#!/usr/bin/env bash
# Set up everything (scripts/setup.sh), then run the static checks
# (scripts/lint.sh: ruff, mypy) and the whole EBTS test suite.
# Extra arguments go to pytest (e.g. scripts/test.sh -k table -x).
# Two pytest processes share the work, a whole test file each at a time
# (pytest-xdist; EBTS_TEST_PROCESSES=1 runs it in one, as plain pytest), in the
# collection's order (tests/conftest.py puts the longest files first).
# --quick (first argument) is the inner loop: it leaves out the tests that
# start processes and the slow in-process ones (pytest -m "not processes and
# not slow"), about 2 minutes.
set -euo pipefail
selection=()
if [ "${1:-}" = "--quick" ]; then
  shift
  selection=(-m "not processes and not slow")
fi
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/prepare.sh"
# Shared-memory segments of Fast DDS processes that were killed would make
# later participants try to use them; remove the stale ones (live ones stay).
fastdds shm clean >/dev/null 2>&1 || true
lint=0
bash scripts/lint.sh || lint=$?
processes="${EBTS_TEST_PROCESSES:-2}"
parallel=()
if [ "$processes" != 1 ]; then
  parallel=(-n "$processes" --dist loadfile --no-loadscope-reorder)
fi
rc=0
python -m pytest "${parallel[@]}" "${selection[@]}" "$@" || rc=$?
if [ "$rc" -eq 5 ]; then
  echo "scripts/test.sh: pytest collected no tests: failing" >&2
fi
if [ "$rc" -eq 0 ] && [ "$lint" -ne 0 ]; then
  echo "scripts/test.sh: the static checks failed (see above)" >&2
  rc=$lint
fi
exit "$rc"
