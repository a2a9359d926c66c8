#!/usr/bin/env bash
# Run a command inside the workspace environment: the venv (the ROS 2 "install prefix" of the
# PyPI wheels), AMENT_PREFIX_PATH, and the colcon overlay in install/ once it exists.
# Usage: tools/ws_env.sh COMMAND [ARGS...]
set -eo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${VENV:-$root/.venv}"
# shellcheck disable=SC1091
source "$venv/bin/activate"
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$root/log/ros}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
if [ -f "$root/install/setup.bash" ]; then
  set +u  # the colcon setup scripts read unset variables
  # shellcheck disable=SC1091
  source "$root/install/setup.bash"
fi
cd "$root"
exec "$@"
