#!/usr/bin/env bash
# The project's static checks, configured in pyproject.toml: ruff (lint and
# format) and mypy (strict for ebts_ga.core). Run from a shell that sourced
# the workspace (scripts/test.sh does); exits non-zero on any finding.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
rc=0
python -m ruff check --quiet . || rc=1
python -m ruff format --check --quiet . || rc=1
python -m mypy --no-error-summary || rc=1
if [ "$rc" -eq 0 ]; then echo "lint: ruff and mypy clean" >&2; fi
exit "$rc"
