#!/usr/bin/env bash
# The sensitivity campaign of issue 15, item 4: each uncertain reading of a lost
# number against our default, 3 seeds x 500 generations, then its report.
#
#   bash reproduction/sensitivity.sh DIR      # start, or continue, the campaign in DIR (outside git)
#   ros2 run ebts_ga report DIR --markdown SENSITIVITY.md --output-dir sensitivity --no-strips
#
# Needs the workspace sourced (scripts/setup.sh). It takes both cores for hours;
# run nothing else meanwhile. Killed, it continues where it stopped when run again.
#
# The readings (one variant each; a variant applies to both agent counts, so the
# report pairs 2 against 4 under the same reading):
#   diagonal   the 2 robots start at No.1 and No.4 (opposite corners), not No.1 and No.2
#   fastwheels wheel speeds 0/4/8/12 px/frame, twice ours
#   longir     IR rays 120 px beyond the rim, twice ours
#   object     a light, sliding object: 0.1 kg (ours 0.5), losing 50 %/s of its speed (ours 99 %)
#   k2x10c/h   K2 ten times ours (20,000 collective, 16,000 hand): "K = 2 6 and 16" with one more lost 0
#   adjacent   a hand is two adjacent fingers (left + lower; right + upper), not two opposed ones
set -euo pipefail
dir=${1:?usage: sensitivity.sh CAMPAIGN_DIR}
if [ -e "$dir/campaign.json" ]; then
  exec ros2 run ebts_ga experiment "$dir" --workers 2 --parallel 2
fi
exec ros2 run ebts_ga experiment "$dir" --seeds 1-3 --generations 500 --workers 2 --parallel 2 \
  --conditions collective:2 collective:4 hand:2 hand:4 \
  collective:2@diagonal \
  collective:2@fastwheels collective:4@fastwheels \
  collective:2@longir collective:4@longir \
  collective:2@object collective:4@object \
  collective:2@k2x10c collective:4@k2x10c hand:2@k2x10h hand:4@k2x10h \
  hand:2@adjacent hand:4@adjacent \
  --variant diagonal='{"start_spots": [1, 4]}' \
  --variant fastwheels='{"wheel_speeds": [0, 4, 8, 12]}' \
  --variant longir='{"ir_range": 120}' \
  --variant object='{"object_mass": 0.1, "object_damping": 0.5}' \
  --variant k2x10c='{"scoring": {"k2": 20000}}' \
  --variant k2x10h='{"scoring": {"k2": 16000}}' \
  --variant adjacent='{"fingers": [[[-200, 0], 0, [-150, 150], -1], [[0, -200], 90, [-150, -150], -1], [[200, 0], 180, [150, -150], -1], [[0, 200], 270, [150, 150], -1]]}'
