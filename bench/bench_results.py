"""Where benchmarks put their figures: bench/results/<name>.json, and the last line of output."""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / 'results'


def write_result(name: str, result: dict) -> None:
    """Save ``result`` as bench/results/<name>.json and print it as the last line (one JSON object)."""
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f'{name}.json').write_text(json.dumps(result, indent=2) + '\n')
    print(json.dumps(result), flush=True)
