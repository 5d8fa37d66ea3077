#!/usr/bin/env sh
# The whole chain with one process per node, as `ros2 launch ... mode:=pipeline`
# runs it, for labs without ROS 2 or that want to see (or change) each step:
#   observe (until the swarm goes quiet, or DURATION) -> reconstruct node
#   (progress on /reconstruct/status, the model on /reconstruct/model) ->
#   twin + replay of the announced model -> report
# SWARM=sim (the default) flies the black-box swarm for the observer; SWARM=live
# records whatever robots publish on this ROS_DOMAIN_ID (set DURATION, since
# motion capture never goes quiet).
# Environment: SWARMTWIN, SCENARIO (aggregation), SWARM (sim), EPISODES (100),
# DURATION (none), IDLE (3 s), TIME_SCALE (200), TRAIN_EPISODES (3000),
# REPLAY_EPISODES (5), OUT (pipeline-out), ROS_DOMAIN_ID (77).
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
export SWARMTWIN="${SWARMTWIN:-swarmtwin}"
export SCENARIO="${SCENARIO:-aggregation}"
export TIME_SCALE="${TIME_SCALE:-200}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-77}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
swarm="${SWARM:-sim}"
episodes="${EPISODES:-100}"
out="${OUT:-pipeline-out}"
case "$swarm" in
  sim|live) ;;
  *) echo "SWARM is sim or live, not $swarm" >&2; exit 2 ;;
esac
if [ -e "$out" ]; then echo "$out exists; set OUT to another folder" >&2; exit 1; fi
mkdir -p "$out"

pids=""
# Stop whatever is still running, however the script ends.
cleanup() {
  for pid in $pids; do kill -INT "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT INT TERM

echo "== record: the observer records until the swarm goes quiet${DURATION:+ or ${DURATION} s pass}"
stop_flags="--until-idle ${IDLE:-3}"
if [ -n "${DURATION:-}" ]; then stop_flags="$stop_flags --duration $DURATION"; fi
if [ "$swarm" = sim ]; then
  "$SWARMTWIN" swarm --scenario "$SCENARIO" --episodes "$episodes" \
    --time-scale "$TIME_SCALE" --delay 3 --quiet &
  pids="$!"
fi
# shellcheck disable=SC2086
TOPICS="${TOPICS:-/cf*/pose,/arena/*}" "$here/observe.sh" "$out/bag" $stop_flags --quiet
wait
pids=""

echo "== reconstruct (progress: ros2 topic echo /reconstruct/status)"
RECONSTRUCT_FLAGS="--node --episodes ${TRAIN_EPISODES:-3000} --demos $episodes ${RECONSTRUCT_FLAGS:-}" \
  "$here/reconstruct.sh" "$out/model" "$out/bag" &
reconstruct=$!
pids="$reconstruct"

echo "== replay, on the twin, of the model /reconstruct/model announces"
"$here/twin.sh" --quiet &
pids="$pids $!"
"$SWARMTWIN" replay --model-topic /reconstruct/model --bag "$out/bag" \
  --time-scale "$TIME_SCALE" --namespace "${NAMESPACE:-/twin}" \
  --episodes "${REPLAY_EPISODES:-5}" --out "$out/report" &
replay=$!
pids="$pids $replay"
# The reconstruction node stays up once it has announced its model; if it
# exits first, it failed, and the replay would wait for nothing.
while kill -0 "$replay" 2>/dev/null; do
  if [ -n "$reconstruct" ] && ! kill -0 "$reconstruct" 2>/dev/null; then
    if wait "$reconstruct"; then
      reconstruct=""
    else
      echo "reconstruction failed; stopping the replay" >&2
      exit 1
    fi
  fi
  sleep 1
done
wait "$replay"
echo "report: $out/report"
