#!/usr/bin/env bash
# Set up everything (scripts/setup.sh), then run the main job: a distributed
# evolution of the collective transport task with 2 robots -- a coordinator
# and one local PyBullet worker process per core, over ROS 2 on loopback --
# recorded to runs/<run id>/ (rosbag2 bag with MCAP, best table, plot); then
# deploy the best table in lockstep on its best episode (a world and one agent
# process per robot), check that the deployed fitness equals the evolved one,
# and leave the deployment bag and a GIF in runs/<run id>/deployment/.
# Extra arguments are ROS parameters for the coordinator, e.g.
#   scripts/evolve.sh -p generations:=2000 -p agents:=4 -p seed:=7
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/prepare.sh"
run_dir="$(ros2 run ebts_ga coordinator --ros-args -p task:=collective -p agents:=2 -p generations:=300 \
  -p seed:=1 -p output_dir:=runs "$@")"
echo "evolved: $run_dir" >&2
ros2 run ebts_sim deploy "$run_dir" --episode best --gif
echo "$run_dir"
