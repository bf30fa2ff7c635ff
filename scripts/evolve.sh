#!/usr/bin/env bash
# Set up everything (scripts/setup.sh), then run the main job: an evolution of
# the collective transport task with 2 robots. Extra arguments go to the
# evolution command (e.g. scripts/evolve.sh --generations 500 --seed 3).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
set +u
# shellcheck disable=SC1091
source "$root/ebts_ws/install/setup.bash"
set -u
cd "$root"
exec ros2 run ebts_sim evolve --task collective --agents 2 --generations 150 --seed 1 \
  --output-dir runs/quickstart "$@"
