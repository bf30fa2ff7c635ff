#!/usr/bin/env bash
# Every benchmark docs/performance.md reports, one after the other, on a quiet machine (they take both cores;
# about 50 minutes on this workplace's 2-core machines, most of it the two paper-scale runs).
# Each prints every round; the JSON results land in bench/results/. Usage: bash bench/run_all.sh
set -euo pipefail
cd "$(dirname "$0")/.."
set +u
# shellcheck disable=SC1091
source ebts_ws/install/setup.bash
set -u
py=.venv/bin/python
for task_agents in "collective 2" "collective 4" "hand 2" "hand 4"; do
  read -r task agents <<<"$task_agents"
  $py bench/eval_speed.py --task "$task" --agents "$agents" --rounds 3
done
$py bench/scaling.py --rounds 3
$py bench/frame_cost.py --rounds 5
$py bench/split_cost.py --rounds 3
$py bench/distributed.py --rounds 3
$py bench/distributed.py --rounds 3 --population 40 --generations 10
$py bench/timeline.py
$py bench/timeline.py --agents 4 --skip --seed 1 --generations 300
$py bench/cpu_share.py
$py bench/slow_worker.py --rounds 3
$py bench/paper_run.py
