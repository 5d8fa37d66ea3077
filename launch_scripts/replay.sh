#!/usr/bin/env sh
# Replay: flies MODEL_DIR on the twin beside a bag (or `--live`), publishes
# /compare/metrics and /viz/markers, and writes a report.
# Usage: launch_scripts/replay.sh MODEL_DIR (BAG_DIR | --live) [replay flags]
set -e
[ $# -ge 2 ] || { echo "usage: $0 MODEL_DIR (BAG_DIR | --live) [replay flags]" >&2; exit 1; }
model="$1"; shift
if [ "$1" = "--live" ]; then against="--live"; else against="--bag $1"; fi
shift
# shellcheck disable=SC2086
exec "${SWARMTWIN:-swarmtwin}" replay --model "$model" $against \
  --time-scale "${TIME_SCALE:-1}" --namespace "${NAMESPACE:-/twin}" \
  --out "${REPORT:-replay-report}" "$@"
