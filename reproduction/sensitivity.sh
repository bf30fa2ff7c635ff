#!/usr/bin/env bash
# The sensitivity campaign of issue 37, item 3: each reading that stays uncertain
# against the defaults, 3 seeds at the paper's generations (2,000 collective,
# 1,000 hand), then its report.
#
#   bash reproduction/sensitivity.sh DIR      # start, or continue, the campaign in DIR (outside git)
#   ros2 run ebts_ga report DIR --markdown SENSITIVITY.md --output-dir sensitivity --no-strips
#
# Needs the workspace sourced (scripts/setup.sh). It takes both cores, two runs
# at a time, for an estimated 5 hours on a 2-core AMD EPYC (from the paper
# campaign's run times; the defaults' runs come from that campaign, below); run
# nothing else meanwhile. Killed, it continues where it stopped when run again.
#
# The readings (one variant each; a variant applies to both agent counts, so the
# report pairs 2 against 4 under the same reading):
#   diagonal   the 2 robots start at No.1 and No.4 (opposite corners), not No.1 and No.2
#   occlusion  a robot between a photo sensor and a light source hides it (photo_occlusion)
#   shove      robots shove each other with unlimited force (robot_contact), the structural
#              reading of the collective task undone alone
#   shoveocc   both: shove and occlusion
#   world      fingertips move in world directions (direction_frame), the structural reading
#              of the hand task undone
#   k2x10c/h   K2 ten times ours (20,000 collective, 16,000 hand): "K = 2 6 and 16" with one more lost 0
# The fitness scale ("over 25[0]" as 250 for the sum over 8 episodes, or 25 per episode)
# needs no runs: the report's claims table reads it both ways.
#
# The defaults' conditions with seeds 1-3 are the paper campaign's runs of those
# seeds, bit for bit (a seed fixes a run): with PAPER set to that campaign's
# directory, their finished run directories are copied in instead of run again.
set -euo pipefail
dir=${1:?usage: sensitivity.sh CAMPAIGN_DIR}
if [ -e "$dir/campaign.json" ]; then
  exec ros2 run ebts_ga experiment "$dir" --workers 2 --parallel 2
fi
if [ -n "${PAPER:-}" ]; then
  mkdir -p "$dir/runs"
  for run in collective-2a collective-4a hand-2a hand-4a; do
    for seed in 1 2 3; do
      if [ -e "$PAPER/runs/$run-s$seed/best_table.json" ]; then
        cp -r "$PAPER/runs/$run-s$seed" "$dir/runs/"
      fi
    done
  done
fi
exec ros2 run ebts_ga experiment "$dir" --seeds 1-3 --workers 2 --parallel 2 \
  --conditions collective:2 collective:4 hand:2 hand:4 \
  collective:2@diagonal \
  collective:2@occlusion collective:4@occlusion \
  collective:2@shove collective:4@shove \
  collective:2@shoveocc collective:4@shoveocc \
  collective:2@k2x10c collective:4@k2x10c \
  hand:2@world hand:4@world \
  hand:2@k2x10h hand:4@k2x10h \
  --variant diagonal='{"start_spots": [1, 4]}' \
  --variant occlusion='{"photo_occlusion": true}' \
  --variant shove='{"robot_contact": "shove"}' \
  --variant shoveocc='{"robot_contact": "shove", "photo_occlusion": true}' \
  --variant world='{"direction_frame": "world"}' \
  --variant k2x10c='{"scoring": {"k2": 20000}}' \
  --variant k2x10h='{"scoring": {"k2": 16000}}'
