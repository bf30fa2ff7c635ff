# EBTS environment hook, sourced by install/setup.{sh,bash,zsh} (colcon.pkg "hooks").
# It brings in what the workspace was built with, so that sourcing the workspace
# alone prepares a shell:
#  - the Python virtual environment whose interpreter the installed executables
#    use (found from their shebang), and, when ROS 2 comes from pip wheels in
#    it, that ROS prefix and its libraries;
#  - the loopback-only Fast DDS profile (set EBTS_DDS_LOOPBACK=0 before
#    sourcing to use every network interface, e.g. for workers on other hosts,
#    or EBTS_DDS_PEERS to discover named hosts by unicast);
#  - a minimal `ros2` (run, pkg) where no real ros2 command is installed.

_ebts_prefix="${COLCON_CURRENT_PREFIX:-}"
_ebts_share="$_ebts_prefix/share/ebts_ga"
_ebts_py="$(sed -n '1s/^#!//p' "$_ebts_prefix/lib/ebts_ga/table" 2>/dev/null)"
_ebts_venv=""
if [ -n "$_ebts_py" ]; then
  _ebts_venv="$(dirname "$(dirname "$_ebts_py")")"
fi

if [ -n "$_ebts_venv" ] && [ -f "$_ebts_venv/pyvenv.cfg" ]; then
  export VIRTUAL_ENV="$_ebts_venv"
  case ":${PATH:-}:" in
    *":$_ebts_venv/bin:"*) ;;
    *) export PATH="$_ebts_venv/bin${PATH:+:$PATH}" ;;
  esac
  if [ -d "$_ebts_venv/share/ament_index" ]; then
    # ROS 2 from pip wheels: the venv is a ROS prefix. Setting the library path
    # here (and the bootstrapper's guard) keeps the wheels from re-executing
    # every Python process, so PIDs and signals stay those of the process started.
    case ":${AMENT_PREFIX_PATH:-}:" in
      *":$_ebts_venv:"*) ;;
      *) AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:-}"
         export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH%:}${AMENT_PREFIX_PATH:+:}$_ebts_venv" ;;
    esac
    for _ebts_lib in "$_ebts_venv/lib" "$_ebts_venv"/lib/python3*/site-packages/ros_*.libs; do
      [ -d "$_ebts_lib" ] || continue
      case ":${LD_LIBRARY_PATH:-}:" in
        *":$_ebts_lib:"*) ;;
        *) export LD_LIBRARY_PATH="$_ebts_lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" ;;
      esac
    done
    export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
  fi
fi

# EBTS_DDS_PEERS: each EBTS process makes its own unicast profile (ebts_ga/ros/dds_profile.py)
if [ "${EBTS_DDS_LOOPBACK:-1}" != "0" ] && [ -z "${EBTS_DDS_PEERS:-}" ]; then
  case "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" in
    ""|*/share/ebts_ga/config/fastdds_loopback.xml)
      export FASTRTPS_DEFAULT_PROFILES_FILE="$_ebts_share/config/fastdds_loopback.xml" ;;
  esac
else
  case "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" in
    */share/ebts_ga/config/fastdds_loopback.xml) unset FASTRTPS_DEFAULT_PROFILES_FILE ;;
  esac
fi

if ! command -v ros2 >/dev/null 2>&1; then
  export PATH="$_ebts_share/fallback/bin${PATH:+:$PATH}"
fi

unset _ebts_prefix _ebts_share _ebts_py _ebts_venv _ebts_lib
