#!/usr/bin/env sh
# Offline reconstruction: MA-GAIL (or --algo bc / ps-airl) from one or more bags.
# Usage: launch_scripts/reconstruct.sh MODEL_DIR BAG_DIR [BAG_DIR...]
set -e
[ $# -ge 2 ] || { echo "usage: $0 MODEL_DIR BAG_DIR [BAG_DIR...]" >&2; exit 1; }
out="$1"; shift
bags=""
for b in "$@"; do bags="$bags --bag $b"; done
# shellcheck disable=SC2086
exec "${SWARMTWIN:-swarmtwin}" reconstruct --scenario "${SCENARIO:-aggregation}" \
  --out "$out" $bags ${RECONSTRUCT_FLAGS:-}
