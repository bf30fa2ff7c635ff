# Sourced by scripts/evolve.sh and scripts/test.sh: set everything up, then
# bring the workspace into this shell.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
set +u
# shellcheck disable=SC1091
source "$root/ebts_ws/install/setup.bash"
set -u
cd "$root"
