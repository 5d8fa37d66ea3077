#!/usr/bin/env bash
# The zoo's baseline: for every zoo controller (scripted and the stateful
# members), its true return (`sim`, 200 episodes, seed 0) beside the random
# swarm's, then what today's learners reconstruct from 400 of its
# demonstrations (seed 11): BC and MA-GAIL (seed 1, default budget), each
# evaluated from 200 random starts (seed 0) with the controller's own bag as
# the observed yardstick (`normalized_observed`: random 0, controller 1).
#
# Resumable: a step whose output exists is skipped. ONLY="homing:convoy ..."
# runs a subset; BIN picks the binary, OUT the folder. Learner ablations:
# LEARN="--memory visited,time" is added to both reconstructions, MAGAIL="--config
# FILE" to MA-GAIL's alone, and BAGS=DIR reuses the bags of an earlier OUT.
set -euo pipefail
BIN=${BIN:-target/release/swarmtwin}
OUT=${OUT:-zoo_baseline}
LEARN=${LEARN:-}
MAGAIL=${MAGAIL:-}
ALL="aggregation:scripted aggregation:patrol aggregation:timer \
homing:scripted homing:convoy homing:persistent \
obstacle_avoidance:scripted obstacle_avoidance:sweeper obstacle_avoidance:wanderer"
mkdir -p "$OUT"

step() { # name, command...: runs unless done, records wall seconds
  local name=$1; shift
  local t0=$SECONDS
  "$@"
  echo "$name $((SECONDS - t0))" >> "$d/seconds.txt"
}

for pair in ${ONLY:-$ALL}; do
  s=${pair%%:*}; c=${pair##*:}; d=$OUT/$s-$c
  mkdir -p "$d"
  echo "== $s $c ($(date +%H:%M:%S))"
  [ -s "$d/sim.json" ] || step sim sh -c "'$BIN' sim --scenario $s --policy $c --episodes 200 --seed 0 --json > '$d/sim.json'"
  bag=$d/bag
  if [ -n "${BAGS:-}" ] && [ -f "$BAGS/$s-$c/bag/metadata.yaml" ]; then
    bag=$BAGS/$s-$c/bag
  elif [ ! -f "$bag/metadata.yaml" ]; then
    rm -rf "$bag"
    step demos sh -c "'$BIN' demos --scenario $s --policy $c --count 400 --seed 11 --out '$bag' > '$d/demos.log'"
  fi
  for algo in bc ma-gail; do
    m=$d/$algo
    if [ ! -f "$m/card.json" ]; then
      rm -rf "$m"
      extra="$LEARN"; [ $algo = ma-gail ] && extra="$extra --seed 1 $MAGAIL"
      step "$algo" sh -c "'$BIN' reconstruct --bag '$bag' --scenario $s --algo $algo $extra --out '$m' > '$d/$algo.log' 2>&1"
    fi
    [ -s "$d/eval_$algo.json" ] || step "eval_$algo" sh -c "'$BIN' eval --model '$m' --scenario $s --init random --episodes 200 --seed 0 --bag '$bag' --json > '$d/eval_$algo.json'"
  done
done

python3 - "$OUT" ${ONLY:-$ALL} <<'PY'
import json, os, sys
out, pairs = sys.argv[1], sys.argv[2:]
def load(p):
    try:
        with open(p) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None
rows = ["| scenario | controller | sim: controller | sim: random | bag's demos | BC return | BC norm. | BC dist | MA-GAIL return | MA-GAIL norm. | MA-GAIL dist | random dist | MA-GAIL s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
for pair in pairs:
    s, c = pair.split(":")
    d = os.path.join(out, f"{s}-{c}")
    sim = load(os.path.join(d, "sim.json")) or {}
    ev = {a: load(os.path.join(d, f"eval_{a}.json")) or {} for a in ("bc", "ma-gail")}
    secs = {}
    if os.path.exists(os.path.join(d, "seconds.txt")):
        for line in open(os.path.join(d, "seconds.txt")):
            k, v = line.split()
            secs[k] = v
    f = lambda v, p=2: "-" if v is None else f"{v:.{p}f}"
    row = [s, c,
           f"{f(sim.get('mean_return'))} ± {f(sim.get('std_return'))}",
           f"{f(sim.get('random_mean_return'))} ± {f(sim.get('random_std_return'))}",
           f(ev["bc"].get("observed_mean_return"))]
    for a in ("bc", "ma-gail"):
        dist = ev[a].get("feature_distance") or {}
        row += [f"{f(ev[a].get('mean_return'))} ± {f(ev[a].get('std_return'))}", f(ev[a].get("normalized_observed"), 3), f(dist.get("model"), 4)]
    row.append(f((ev["ma-gail"].get("feature_distance") or {}).get("random"), 4))
    row.append(secs.get("ma-gail", "-"))
    rows.append("| " + " | ".join(row) + " |")
table = "\n".join(rows)
print(table)
with open(os.path.join(out, "table.md"), "w") as fh:
    fh.write(table + "\n")
PY
