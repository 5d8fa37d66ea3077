#!/usr/bin/env sh
# The twin swarm: /twin/cf{i}/goal_pose in, /twin/cf{i}/pose out; clamps goals to
# the geofence, rejects NaN goals, holds position when goals stop.
exec "${SWARMTWIN:-swarmtwin}" twin \
  --scenario "${SCENARIO:-aggregation}" \
  --time-scale "${TIME_SCALE:-1}" \
  --namespace "${NAMESPACE:-/twin}" \
  "$@"
