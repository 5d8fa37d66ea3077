#!/bin/sh
# Runs a command in a private network namespace whose only interface is loopback,
# so that DDS discovery (which multicasts on every interface) never leaves this
# machine: for tests, benchmarks and demos on a shared network. Needs root (or
# user namespaces). Nested calls run the command directly.
#   launch_scripts/loopback_only.sh swarmtwin bench observer
if [ "${SWARMTWIN_LOOPBACK_ONLY:-}" = 1 ]; then exec "$@"; fi
exec unshare -n sh -c 'ip link set lo up && SWARMTWIN_LOOPBACK_ONLY=1 exec "$@"' loopback_only "$@"
