#!/usr/bin/env sh
# The observer: records the robots' pose topics (Crazyswarm2 names by default) and
# the arena topics to a rosbag2 MCAP bag until ctrl-c. Point it at real Crazyflies
# by running it on the motion-capture machine's ROS_DOMAIN_ID.
# Usage: launch_scripts/observe.sh BAG_DIR [extra observe flags]
set -e
[ $# -ge 1 ] || { echo "usage: $0 BAG_DIR [observe flags]" >&2; exit 1; }
out="$1"; shift
exec "${SWARMTWIN:-swarmtwin}" observe --out "$out" \
  --topics "${TOPICS:-/cf*/pose,/cf*/odom,/tf,/arena/*}" "$@"
