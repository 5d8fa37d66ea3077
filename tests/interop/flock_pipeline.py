#!/usr/bin/env python3
"""A flock of five in continuous space, end to end (run by .ci/run inside a
loopback-only network namespace: the demo's twin and replay talk DDS).

`foreign_swarms.py` writes the flock's recording with `rosbags` (ten runs of
123 s at 100 Hz, never hovering, markers at each start); `scenario from-bag
--discretise` reads it onto cells, `bag check` keeps every run, and `demo
--bag` learns it with MA-GAIL and flies the model on the twin. The twin's
feature distance to the recorded poses, in metres, must be under half a
random swarm's, and its return at least 0.8 of the flock's own.

Usage: flock_pipeline.py SWARMTWIN SCRATCH
"""

import json
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import foreign_swarms as fs  # noqa: E402

TRAIN_EPISODES = 1000


def run(cmd):
    print("$ " + " ".join(map(str, cmd)), flush=True)
    out = subprocess.run(list(map(str, cmd)), capture_output=True, text=True, timeout=900)
    if out.returncode != 0:
        print(out.stdout[-2000:], out.stderr[-4000:], sep="\n")
        raise SystemExit(f"FAIL: exit {out.returncode}")
    return out.stdout, out.stderr


def main():
    binary, scratch = str(Path(sys.argv[1]).resolve()), Path(sys.argv[2])
    scratch.mkdir(parents=True, exist_ok=True)
    started = time.time()
    preset = fs.replace(fs.PRESETS["flock"], episodes=10)
    bag, truth = fs.write(preset, scratch)
    scenario = scratch / "flock.toml"
    run([binary, "scenario", "from-bag", bag, "--discretise", "--origin=-1.5,-1.5", "--out", scenario])
    out, _ = run([binary, "bag", "check", bag, "--scenario", scenario, "--json"])
    q = json.loads(out)["quality"]
    if q["episodes_kept"] != len(truth["flock"]):
        raise SystemExit(f"FAIL: {q['episodes_kept']} of {len(truth['flock'])} runs kept")
    print(f"read onto cells: {q['discretised']}")
    out, _ = run([binary, "demo", "--bag", bag, "--scenario", scenario, "--train-episodes",
                  TRAIN_EPISODES, "--time-scale", 50, "--replay-episodes", 5, "--seed", 1,
                  "--out", scratch / "demo", "--json"])
    row = json.loads(out)["rows"][0]
    twin, random = row["feature_distance_m"]
    ratio = row["return_ratio"]
    print(f"twin {twin:.4f} m, random {random:.4f} m from the recorded poses; twin/obs {ratio:.3f}; "
          f"stages {row['stage_seconds']} s; {time.time() - started:.0f} s in all")
    if not (twin < 0.5 * random and ratio >= 0.8 and row["twin_passes"]):
        raise SystemExit("FAIL: the twin is not within half a random swarm's distance of the flock")
    print("flock pipeline passed")


if __name__ == "__main__":
    main()
