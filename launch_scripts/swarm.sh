#!/usr/bin/env sh
# The black-box swarm: a hidden controller flies the motion layer and publishes
# /cf{i}/pose, /arena/entities and /arena/episode. Extra arguments pass through,
# e.g. `launch_scripts/swarm.sh --controller scripted --epsilon 0.25`.
# Environment: SWARMTWIN (the binary), SCENARIO, EPISODES, TIME_SCALE,
# ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE.
exec "${SWARMTWIN:-swarmtwin}" swarm \
  --scenario "${SCENARIO:-aggregation}" \
  --episodes "${EPISODES:-10}" \
  --time-scale "${TIME_SCALE:-1}" \
  "$@"
