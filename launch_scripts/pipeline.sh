#!/usr/bin/env sh
# The whole pipeline with one process per node, as `swarmtwin demo` runs it, for
# labs that want to see (or change) each step:
#   swarm -> observe -> bag -> reconstruct -> twin + replay -> report
# Environment: SWARMTWIN, SCENARIO (aggregation), EPISODES (100), TIME_SCALE (200),
# TRAIN_EPISODES (3000), OUT (pipeline-out), ROS_DOMAIN_ID (77).
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
export SWARMTWIN="${SWARMTWIN:-swarmtwin}"
export SCENARIO="${SCENARIO:-aggregation}"
export TIME_SCALE="${TIME_SCALE:-200}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-77}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
out="${OUT:-pipeline-out}"
if [ -e "$out" ]; then echo "$out exists; set OUT to another folder" >&2; exit 1; fi
mkdir -p "$out"

observer=""
twin=""
# Stop whatever is still running, however the script ends.
cleanup() {
  for pid in $observer $twin; do kill -INT "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT INT TERM

echo "== record: the observer records while the swarm flies"
TOPICS='/cf*/pose,/arena/*' "$here/observe.sh" "$out/bag" --quiet &
observer=$!
EPISODES="${EPISODES:-100}" "$here/swarm.sh" --delay 3 --quiet
sleep 1
kill -INT "$observer"
wait "$observer"
observer=""

echo "== reconstruct"
RECONSTRUCT_FLAGS="--episodes ${TRAIN_EPISODES:-3000} --demos ${EPISODES:-100}" \
  "$here/reconstruct.sh" "$out/model" "$out/bag"

echo "== replay on the twin"
"$here/twin.sh" --quiet &
twin=$!
REPORT="$out/report" "$here/replay.sh" "$out/model" "$out/bag" --episodes 5
kill -INT "$twin"
wait "$twin" || true
twin=""
echo "report: $out/report"
