#!/usr/bin/env python3
"""swarmtwin ingests swarms it never flew (run by .ci/run).

For every preset of `foreign_swarms.py` (bags written by `rosbags`, controllers
and motion of that module's own), this writes the bag and its truth.json, reads
the bag back with mcap-ros2-support and rosbags, then checks with the swarmtwin CLI:

- `scenario from-bag`: robots, grid, the arena's corner, control period, take-off
  and episode length, as is and with the arena's true size pinned (`--grid`, and
  `--origin` for an arena not cornered at (0, 0)); with an aggregation reward
  written into its `[reward]` table, `reconstruct --algo bc` and `eval --init
  dataset --bag` (a `normalized_observed` score);
- with the pinned scenario, `bag check --json`: the inferred control period within
  1 % and the phase within 0.1 s of the truth, no gaps, every episode found and
  kept; and `bag export` to CSV and to JSON: every cell and action equal to what
  the controllers chose, episodes numbered as the bag's markers (or 0.. without);
- `bag check` with the built-in aggregation scenario: exit 1 naming the
  difference and the pins where the swarm's timing is not that scenario's;
- a swarm in continuous space (`flock`, its truth its poses): refused as one
  that does not hover, with `--discretise` offered; read onto cells with it,
  every cell the walk of the bag's poses by the documented rule, every pose
  as near the truth as its noise allows;
- a preset that no pose can split into runs (`refuse`): `scenario from-bag` or
  `bag check` exits 1 naming markers and one bag per run;
- a malformed bag written with the `mcap` library (`/cf1/pose` typed PoseStamped
  carrying nav_msgs/Odometry's schema and data, an episode that is otherwise
  complete): `bag check` fails without a panic and names `/cf1/pose`, while the
  same episode written honestly passes.

One line per check; exit status 1 if any failed.

Usage: foreign_check.py SWARMTWIN SCRATCH [--presets a,b] [--no-learn]
"""

import argparse
import csv
import json
import math
import re
import subprocess
import sys
import time
from pathlib import Path

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

sys.path.insert(0, str(Path(__file__).resolve().parent))
import foreign_swarms as fs  # noqa: E402

AGGREGATION_REWARD = 'kind = "aggregation"\nthreshold = 1.5\nc = 1.0\n'
FAILURES = []


def report(ok, preset, check, detail, command=None):
    """Prints one check's line; remembers a failure."""
    line = f"{'ok  ' if ok else 'FAIL'} {preset:12} {check:18} {detail}"
    if not ok and command:
        line += f"\n     command: {' '.join(map(str, command))}"
    print(line, flush=True)
    if not ok:
        FAILURES.append(f"{preset} {check}")
    return ok


def run(command, timeout=600):
    """Runs a swarmtwin command; returns (exit code, stdout, stderr)."""
    out = subprocess.run(list(map(str, command)), capture_output=True, text=True, timeout=timeout)
    return out.returncode, out.stdout, out.stderr


def last_line(text, limit=400):
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return (lines[-1] if lines else "")[:limit]


def robot_ids(truth):
    """What the pose pattern's `*` stands for in each robot's name."""
    flags = truth["flags"]
    if flags and flags[0] == "--poses":
        return truth["robots"]  # the names in the messages
    pattern = flags[1] if flags else "/cf*/pose"
    prefix, suffix = pattern.split("*")
    if pattern.startswith("/"):
        names = [f"/{r}/pose" for r in truth["robots"]]
    else:
        names = truth["robots"]
    return [n[len(prefix):len(n) - len(suffix)] for n in names]


def cell_of(x, y, origin=(0.0, 0.0)):
    """The grid cell of a position, metres, in an arena whose corner is `origin`."""
    return [int(math.floor((x - origin[0]) / fs.CELL_M)), int(math.floor((y - origin[1]) / fs.CELL_M))]


def read_back(bag, truth):
    """Per robot, (ns, x, y) of every pose in the bag, read with mcap-ros2-support and
    cross-checked against rosbags' AnyReader; and the markers as (ns, value)."""
    from mcap_ros2.reader import read_ros2_messages
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    robots = truth["robots"]
    tracks, markers = {r: [] for r in robots}, []
    for f in sorted(Path(bag).glob("*.mcap")):
        for m in read_ros2_messages(str(f)):
            topic, msg = m.channel.topic, m.ros_msg
            if topic == "/arena/episode":
                markers.append((m.log_time_ns, msg.data))
            elif topic == "/poses":
                for named in msg.poses:
                    if named.name in tracks:
                        v = named.pose.position
                        tracks[named.name].append((m.log_time_ns, v.x, v.y))
            elif topic == "/bodies":
                for body in msg.bodies:
                    if body.label in tracks:
                        v = body.pose.position
                        tracks[body.label].append((m.log_time_ns, v.x, v.y))
            elif topic == "/tf":
                for t in msg.transforms:
                    if t.child_frame_id in tracks:
                        v = t.transform.translation
                        tracks[t.child_frame_id].append((m.log_time_ns, v.x, v.y))
            elif topic.endswith("/pose") and topic.split("/")[1] in tracks:
                stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                assert stamp == m.log_time_ns == m.publish_time_ns, (topic, stamp, m.log_time_ns)
                p = msg.pose.pose.position if hasattr(msg.pose, "covariance") else msg.pose.position
                tracks[topic.split("/")[1]].append((stamp, p.x, p.y))
    count = 0
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            count += 1
    return tracks, markers, count


def verify(folder):
    """Checks that the bag in `folder` resamples to its truth.json (sampling a quarter
    period, at most half the take-off, before each next goal). Returns (the first
    problem or None, the number of messages rosbags deserialised)."""
    folder = Path(folder)
    truth = json.loads((folder / "truth.json").read_text())
    tm = truth["timing"]
    tracks, markers, count = read_back(folder / "bag", truth)
    if truth["markers"] and [v for _, v in markers] != truth["episode_ids"]:
        return f"markers {markers} are not {truth['episode_ids']}", count
    lead = min(tm["control_period_s"] / 4, tm["phase_s"] / 2)
    for e, (start, ep) in enumerate(zip(truth["episode_start_ns"], truth["cells"])):
        for a, robot in enumerate(truth["robots"]):
            track = tracks[robot]
            for k, row in enumerate(ep):
                at = start + round((tm["phase_s"] + k * tm["control_period_s"] - lead) * 1e9)
                ns, x, y = min(track, key=lambda p: abs(p[0] - at))
                if (abs(ns - at) > 0.5e9 / tm["pose_rate_hz"] + 1
                        or cell_of(x, y, truth["origin"]) != row[a]):
                    return f"episode {e} step {k} {robot}: pose {(ns, x, y)} at {at}, truth {row[a]}", count
    for ep in truth["cells"]:
        for row in ep:
            if len({tuple(c) for c in row}) != len(row):
                return f"shared cell in {row}", count
        for prev, row in zip(ep, ep[1:]):
            if any(abs(p[0] - c[0]) + abs(p[1] - c[1]) > 1 for p, c in zip(prev, row)):
                return f"a jump between {prev} and {row}", count
    return None, count


def check_bag(binary, bag, truth, scenario):
    """`bag check --json`: timing, gaps, episodes. Returns the quality report or None."""
    p = truth["preset"]
    cmd = [binary, "bag", "check", bag, "--scenario", scenario, *truth["flags"], "--json"]
    code, out, err = run(cmd)
    if not report(code == 0, p, "bag check", f"exit {code} {last_line(err)}", cmd):
        return None
    q = json.loads(out)["quality"]
    tm, want = q.get("timing") or {}, truth["timing"]
    inferred = tm.get("inferred") or {}
    origin = f"origin {tm.get('origin')}"
    for key, truth_key, tol in (("control_period_s", "control_period_s", 0.01 * want["control_period_s"]),
                                ("phase_s", "phase_s", truth.get("phase_tolerance_s", 0.1))):
        used, told = tm.get(key), inferred.get(key)
        ok = all(v is not None and abs(v - want[truth_key]) <= tol for v in (used, told))
        report(ok, p, key, f"used {used}, inferred from the poses {told} ({origin}); "
               f"truth {want[truth_key]} (within {tol:.3g})", cmd)
    gaps = q.get("gaps")
    report(gaps == [], p, "gaps", f"{len(gaps) if gaps is not None else None} gaps"
           + (f", first {gaps[:3]}" if gaps else ""), cmd)
    n = len(truth["cells"])
    found, kept = q.get("episodes_found"), q.get("episodes_kept")
    report(found == kept == n, p, "episodes", f"found {found}, kept {kept}, truth {n}"
           + (f"; missing {q.get('missing_robots')[:3]} shared {q.get('shared_cells')}"
              if found != n or kept != n else ""), cmd)
    return q


def check_refused(binary, bag, truth, scratch):
    """A recording whose runs no pose tells apart: `scenario from-bag`, or else
    `bag check` with the scenario it wrote, exits 1 naming markers and one bag
    per run; no demonstration is handed on as complete."""
    p = truth["preset"]
    toml_path = scratch / f"{p}_from_bag.toml"
    cmd = [binary, "scenario", "from-bag", bag, *truth["flags"], "--out", toml_path]
    code, _, err = run(cmd)
    if code == 0:
        cmd = [binary, "bag", "check", bag, "--scenario", toml_path, *truth["flags"]]
        code, _, err = run(cmd)
    named = "/arena/episode markers" in err and "own bag" in err
    report(code == 1 and named, p, "refused", f"exit {code} (want 1) by `{cmd[1]}`, names markers "
           f"and one bag per run: {named}; {last_line(err)}", cmd)
    # A lab that pins the swarm's true timing anyway: episodes cut by fixed length
    # where the runs did not start disagree with the robots' moves and are left
    # out; whatever is exported equals the truth.
    want = truth["timing"]
    o = truth["origin"]
    pinned = scratch / f"{p}_pinned_timing.toml"
    pinned.write_text(
        f'name = "{p}"\n[grid]\nwidth = {fs.GRID}\nheight = {fs.GRID}\n[agents]\n'
        f'count = {len(truth["robots"])}\nperception_range = 9\n[entities]\nkind = "active_uav"\n'
        f'cells = []\n[episode]\nsteps = {want["steps"]}\ntiming = "pinned"\n[reward]\n'
        f'{AGGREGATION_REWARD}[motion]\narena_origin_m = [{o[0]}, {o[1]}]\n'
        f'arena_x_m = {fs.GRID * fs.CELL_M}\narena_y_m = {fs.GRID * fs.CELL_M}\n'
        f'hover_height_m = {fs.HOVER_M}\ncontrol_period_s = {want["control_period_s"]}\n'
        f'takeoff_s = {want["phase_s"]}\n')
    path = scratch / f"{p}_pinned.json"
    cmd = [binary, "bag", "export", bag, "--scenario", pinned, *truth["flags"], "--out", path]
    code, _, err = run(cmd)
    demos = json.loads(path.read_text())["demonstrations"] if code == 0 and path.exists() else []
    wrong = [d["episode"] for d in demos if d["episode"] >= len(truth["cells"])
             or d["cells"] != truth["cells"][d["episode"]]]
    report(not wrong, p, "pinned: only right", f"exit {code}, exported {[d['episode'] for d in demos]}"
           f", wrong cells in {wrong} {last_line(err)}", cmd)


def check_strict(binary, bag, truth, scenario="aggregation"):
    """A scenario whose numbers the poses contradict is refused, not overridden:
    `bag check` with the built-in aggregation scenario (6 s after a 3 s take-off,
    50 steps) exits 1 naming the difference where the swarm's timing differs,
    and passes where it is the same (and the arena's corner is at (0, 0))."""
    p, want = truth["preset"], truth["timing"]
    same = (abs(want["control_period_s"] - 6.0) < 1e-9 and abs(want["phase_s"] - 3.0) < 1e-9
            and want["steps"] == 50)
    if same and truth["origin"] != [0.0, 0.0]:
        return
    cmd = [binary, "bag", "check", bag, "--scenario", scenario, *truth["flags"]]
    code, _, err = run(cmd)
    if same:
        report(code == 0, p, "scenario agrees", f"exit {code} (want 0) {last_line(err)}", cmd)
        return
    named = "in doubt" in err and "pinned" in err and "scenario from-bag" in err
    report(code == 1 and named, p, "scenario refused", f"exit {code} (want 1), names the "
           f"difference and the pins: {named}; {last_line(err)}", cmd)


def compare_cells(truth, episodes, cells, actions):
    """The first difference between exported demonstrations and the truth, or None."""
    if episodes != truth["episode_ids"]:
        return f"episodes {episodes}, truth {truth['episode_ids']}"
    for e, (got, want) in enumerate(zip(cells, truth["cells"])):
        if len(got) != len(want):
            return f"episode {episodes[e]}: {len(got)} steps + start, truth {len(want)}"
        for k, (g, w) in enumerate(zip(got, want)):
            if g != w:
                return f"episode {episodes[e]} step {k}: cells {g}, truth {w}"
    for e, (got, want) in enumerate(zip(actions, truth["actions"])):
        for k, (g, w) in enumerate(zip(got, want)):
            if g != w:
                return f"episode {episodes[e]} step {k}: actions {g}, truth {w}"
    return None


def read_csv(path, steps):
    episodes, cells, actions, robots = [], {}, {}, {}
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        e, k, a = int(r["episode"]), int(r["step"]), int(r["agent"])
        if e not in cells:
            episodes.append(e)
            cells[e], actions[e] = {}, {}
        cells[e].setdefault(k, {})[a] = [int(r["x"]), int(r["y"])]
        if k < steps:
            actions[e].setdefault(k, {})[a] = int(r["action"]) if r["action"] != "" else None
        robots[a] = r["robot"]

    def table(d):
        return [[d[k][a] for a in sorted(d[k])] for k in sorted(d)]

    return (episodes, [table(cells[e]) for e in episodes], [table(actions[e]) for e in episodes],
            [robots[a] for a in sorted(robots)])


def check_export(binary, bag, truth, scratch, scenario):
    p = truth["preset"]
    steps = truth["timing"]["steps"]
    names = (truth["robots"], robot_ids(truth))
    for fmt in ("csv", "json"):
        out = scratch / f"{p}.{fmt}"
        cmd = [binary, "bag", "export", bag, "--scenario", scenario, *truth["flags"], "--out", out]
        code, _, err = run(cmd)
        if not report(code == 0 and out.exists(), p, f"export {fmt}", f"exit {code} {last_line(err)}", cmd):
            continue
        if fmt == "csv":
            episodes, cells, actions, robots = read_csv(out, steps)
        else:
            doc = json.loads(out.read_text())
            demos = doc["demonstrations"]
            episodes = [d["episode"] for d in demos]
            cells = [d["cells"] for d in demos]
            actions = [d["actions"][:steps] for d in demos]
            robots = doc["robots"]
            tm = doc.get("timing") or {}
            report(abs((tm.get("control_period_s") or 0) - truth["timing"]["control_period_s"])
                   <= 0.01 * truth["timing"]["control_period_s"], p, "export timing",
                   f"JSON timing {tm}", cmd)
        problem = compare_cells(truth, episodes, cells, actions)
        n = sum(len(ep) for ep in truth["cells"]) * len(truth["robots"])
        report(problem is None, p, f"{fmt} cells", problem or
               f"{len(episodes)} episodes, all {n} cells and their actions as the controllers chose", cmd)
        report(robots in names, p, f"{fmt} robots", f"{robots}, truth {names[0]} or {names[1]}", cmd)


def with_reward(text, reward):
    """`text` with its `[reward]` table's body replaced by `reward`, nothing else touched."""
    lines = text.splitlines(keepends=True)
    start = next((i for i, line in enumerate(lines) if line.strip() == "[reward]"), None)
    if start is None:
        return text.rstrip("\n") + "\n\n[reward]\n" + reward
    end = next((i for i in range(start + 1, len(lines))
                if re.match(r"\s*\[", lines[i])), len(lines))
    return "".join(lines[:start + 1]) + reward + "".join(["\n"] + lines[end:] if end < len(lines) else [])


def check_scenario(binary, bag, truth, scratch, learn):
    """`scenario from-bag`, as is and with the arena pinned (`--grid`, and
    `--origin` for an arena whose corner is not at (0, 0)); `reconstruct` and
    `eval` on the scenario written. Returns the pinned scenario, with an
    aggregation reward, or None."""
    p, want = truth["preset"], truth["timing"]
    toml_path = scratch / f"{p}_from_bag.toml"
    cmd = [binary, "scenario", "from-bag", bag, *truth["flags"], "--out", toml_path]
    code, _, err = run(cmd)
    if not report(code == 0 and toml_path.exists(), p, "from-bag", f"exit {code} {last_line(err)}", cmd):
        return None
    s = tomllib.loads(toml_path.read_text())
    m, g = s.get("motion", {}), s.get("grid", {})
    origin = m.get("arena_origin_m", [0.0, 0.0])
    got = {"agents.count": s.get("agents", {}).get("count"), "grid": [g.get("width"), g.get("height")],
           "episode.steps": s.get("episode", {}).get("steps")}
    # A recording shows the cells the robots were seen in and the fixed entities'
    # cells, not the arena beyond them: the grid is exactly that extent, from
    # the arena's corner at (0, 0) when every cell seen lies beyond it, else from
    # the least cell seen.
    visited = [c for ep in truth["cells"] for row in ep for c in row]
    entity_cells = [list(c) for c in fs.ENTITY_CELLS] if truth["entities"] else []
    seen = visited + entity_cells
    at_zero = truth["origin"] == [0.0, 0.0]
    low = [0, 0] if at_zero else [min(c[i] for c in seen) for i in (0, 1)]
    need = [max(c[0] for c in seen) + 1 - low[0], max(c[1] for c in seen) + 1 - low[1]]
    expect = {"agents.count": len(truth["robots"]), "grid": need, "episode.steps": want["steps"]}
    report(got == expect, p, "from-bag shape", f"{got}, truth {expect}", cmd)
    want_origin = [truth["origin"][i] + low[i] * fs.CELL_M for i in (0, 1)]
    report(all(abs(origin[i] - want_origin[i]) < 0.01 for i in (0, 1)), p, "from-bag origin",
           f"arena_origin_m {origin}, truth {want_origin} (the arena's corner "
           f"{truth['origin']} + the least cell seen {low})", cmd)
    want_entities = [[c[0] - low[0], c[1] - low[1]] for c in entity_cells]
    entities = s.get("entities", {}).get("cells", [])
    report(entities == want_entities, p, "from-bag entities",
           f"entities {entities}, truth {want_entities}", cmd)
    # The arena's true size and corner, given with --grid and --origin.
    wide_path = scratch / f"{p}_from_bag_grid.toml"
    pin = [] if at_zero else [f"--origin={truth['origin'][0]},{truth['origin'][1]}"]
    cmd = [binary, "scenario", "from-bag", bag, *truth["flags"], "--grid", f"{fs.GRID}x{fs.GRID}",
           *pin, "--out", wide_path]
    code, _, err = run(cmd)
    wide = tomllib.loads(wide_path.read_text()) if code == 0 and wide_path.exists() else {}
    wg, wm = wide.get("grid", {}), wide.get("motion", {})
    ok = [wg.get("width"), wg.get("height")] == [fs.GRID, fs.GRID]
    ok &= abs(wm.get("arena_x_m", 0.0) - fs.GRID * fs.CELL_M) < 1e-6
    wide_origin = wm.get("arena_origin_m", [0.0, 0.0])
    ok &= all(abs(wide_origin[i] - truth["origin"][i]) < 1e-6 for i in (0, 1))
    report(ok, p, "from-bag --grid", f"exit {code} grid {wg} arena_x_m {wm.get('arena_x_m')} "
           f"arena_origin_m {wide_origin}; truth {fs.GRID} x {fs.GRID}, {fs.GRID * fs.CELL_M} m "
           f"from {truth['origin']} {last_line(err)}", cmd)
    if code == 0 and wide_path.exists():
        pinned = scratch / f"{p}_pinned.toml"
        pinned.write_text(with_reward(wide_path.read_text(), AGGREGATION_REWARD))
    else:
        pinned = None
    period, takeoff = m.get("control_period_s"), m.get("takeoff_s", 0.0)
    ok = period is not None and abs(period - want["control_period_s"]) <= 0.01 * want["control_period_s"]
    ok &= abs(takeoff - want["phase_s"]) <= truth.get("phase_tolerance_s", 0.1)
    report(ok, p, "from-bag timing", f"control_period_s {period}, takeoff_s {takeoff}; truth "
           f"{want['control_period_s']}, {want['phase_s']}", cmd)
    if not learn:
        return pinned
    edited = scratch / f"{p}_scenario.toml"
    edited.write_text(with_reward(toml_path.read_text(), AGGREGATION_REWARD))
    model = scratch / f"{p}_bc"
    cmd = [binary, "reconstruct", "--bag", bag, "--scenario", edited, "--algo", "bc", "--seed", "1",
           "--out", model, *truth["flags"]]
    t = time.time()
    code, _, err = run(cmd)
    took = f"exit {code} in {time.time() - t:.1f} s {last_line(err)}"
    if not report(code == 0, p, "reconstruct bc", took, cmd):
        return pinned
    cmd = [binary, "eval", "--model", model, "--scenario", edited, "--episodes", "20", "--init",
           "dataset", "--bag", bag, "--seed", "0", "--json"]
    if truth["flags"] and truth["flags"][0] in run([binary, "eval", "--help"])[1]:
        cmd += truth["flags"]
    t = time.time()
    code, out, err = run(cmd)
    if not report(code == 0, p, "eval", f"exit {code} in {time.time() - t:.1f} s {last_line(err)}", cmd):
        return pinned
    r = json.loads(out)
    score = r.get("normalized_observed")
    report(score is not None, p, "eval observed", f"normalized_observed {score}, "
           f"mean return {r.get('mean_return')}, observed {r.get('observed_mean_return')}, "
           f"random {r.get('random_mean_return')}", cmd)
    return pinned


def walk(points, origin, cell, size):
    """The cells swarmtwin's `timing = "sampled"` reads poses as, written here
    from its documented rule: at each step every robot's nearest cell, walked
    as the grid world moves (agents in id order, one move to a 4-neighbour a
    step along the larger offset first, else the other; never onto a cell
    another agent holds); at the start, an agent whose nearest cell is taken
    stands on the free cell whose centre is nearest its pose."""
    (ox, oy), (w, h) = origin, size

    def nearest(p):
        return (min(max(math.floor((p[0] - ox) / cell), 0), w - 1),
                min(max(math.floor((p[1] - oy) / cell), 0), h - 1))

    def free_near(p, c, taken):
        for r in range(1, max(w, h) + 1):
            best = None
            for dx in range(-r, r + 1):
                for dy in range(-r, r + 1):
                    if max(abs(dx), abs(dy)) != r:
                        continue
                    q = (c[0] + dx, c[1] + dy)
                    if not (0 <= q[0] < w and 0 <= q[1] < h) or q in taken:
                        continue
                    d = math.hypot(ox + (q[0] + 0.5) * cell - p[0], oy + (q[1] + 0.5) * cell - p[1])
                    if best is None or d < best[0]:
                        best = (d, q)
            if best:
                return best[1]
        return c

    sign = lambda v: (v > 0) - (v < 0)  # noqa: E731
    cells = []
    for step, row in enumerate(points):
        now = list(cells[-1]) if cells else []
        for a, p in enumerate(row):
            target = nearest(p)
            if step == 0:
                now.append(free_near(p, target, now) if target in now else target)
                continue
            at = now[a]
            dx, dy = target[0] - at[0], target[1] - at[1]
            moves = [(at[0] + sign(dx), at[1]) if dx else None, (at[0], at[1] + sign(dy)) if dy else None]
            if abs(dy) > abs(dx):
                moves.reverse()
            for m in moves:
                if m is not None and m not in now:
                    now[a] = m
                    break
        cells.append(now)
    return cells


def check_continuous(binary, bag, truth, scratch, learn):
    """A swarm in continuous space (its truth: its poses). `scenario from-bag`
    says plainly that it does not hover and offers `--discretise`; a lattice
    scenario's `bag check` refuses it naming `--discretise`; `scenario from-bag
    --discretise` writes a `timing = "sampled"` scenario; with it `bag check`
    keeps every episode, and `bag export` gives, cell for cell, the walk this
    file computes from the bag's poses by the documented rule, and poses as near
    the truth as their noise allows at every step; BC learns it."""
    p, flags = truth["preset"], truth["flags"]
    out = scratch / f"{p}_from_bag.toml"
    cmd = [binary, "scenario", "from-bag", bag, *flags, "--out", out]
    code, _, err = run(cmd)
    said = "do not hover between moves" in err and "--discretise" in err
    report(code == 1 and said and not out.exists(), p, "from-bag says",
           f"exit {code} (want 1), says it does not hover and offers --discretise: {said}; "
           f"{last_line(err)[:200]}", cmd)
    cmd = [binary, "bag", "check", bag, "--scenario", "aggregation", *flags]
    code, o, err = run(cmd)
    report(code == 1 and "--discretise" in o + err, p, "lattice refused",
           f"exit {code} (want 1), names --discretise: {'--discretise' in o + err}", cmd)
    sampled = scratch / f"{p}_sampled.toml"
    cmd = [binary, "scenario", "from-bag", bag, *flags, "--discretise",
           f"--origin={truth['origin'][0]},{truth['origin'][1]}", "--out", sampled]
    code, _, err = run(cmd)
    if not report(code == 0 and sampled.exists(), p, "discretise", f"exit {code} {last_line(err)}", cmd):
        return
    doc = tomllib.loads(sampled.read_text())
    m, grid = doc["motion"], doc["grid"]
    period, cell = m["control_period_s"], m["arena_x_m"] / grid["width"]
    origin = m.get("arena_origin_m", [0.0, 0.0])
    ok = doc["episode"]["timing"] == "sampled" and 0.1 <= cell <= 0.5 and origin == truth["origin"]
    ok &= doc["episode"]["steps"] == math.floor(truth["episode_s"] / period + 1e-6)
    report(ok, p, "sampled scenario", f"timing {doc['episode']['timing']}, cells of {cell:.3f} m "
           f"from {origin}, {doc['episode']['steps']} steps of {period} s", cmd)
    cmd = [binary, "bag", "check", bag, "--scenario", sampled, *flags, "--json"]
    code, o, err = run(cmd)
    if not report(code == 0, p, "bag check", f"exit {code} {last_line(err)}", cmd):
        return
    q = json.loads(o)["quality"]
    n, d = len(truth["flock"]), q.get("discretised") or {}
    report(q["episodes_found"] == q["episodes_kept"] == n and d.get("agent_steps"), p, "episodes",
           f"found {q['episodes_found']}, kept {q['episodes_kept']}, truth {n}; read onto cells: {d}", cmd)
    export = scratch / f"{p}.json"
    cmd = [binary, "bag", "export", bag, "--scenario", sampled, *flags, "--out", export]
    code, _, err = run(cmd)
    if not report(code == 0, p, "export json", f"exit {code} {last_line(err)}", cmd):
        return
    demos = json.loads(export.read_text())["demonstrations"]
    tracks, _, _ = read_back(bag, truth)
    preset, steps = fs.PRESETS[p], doc["episode"]["steps"]
    problems, offsets = [], []
    for e, (demo, start) in enumerate(zip(demos, truth["episode_start_ns"])):
        times = [start + round(k * period * 1e9) for k in range(steps + 1)]
        points = [[min(tracks[r], key=lambda q: abs(q[0] - t))[1:] for r in truth["robots"]]
                  for t in times]
        want = [[list(c) for c in row] for row in walk(points, origin, cell, (grid["width"], grid["height"]))]
        if demo["cells"] != want:
            k = next(k for k, (a, b) in enumerate(zip(demo["cells"], want)) if a != b)
            problems.append(f"episode {e} step {k}: {demo['cells'][k]}, the walk {want[k]}")
        for k, row in enumerate(demo.get("positions_m") or []):
            for r, (x, y) in enumerate(row):
                tx, ty = fs.flock_xy(preset, truth["flock"][e], e, r, k * period)
                offsets.append(math.hypot(x - tx, y - ty))
        if len(demo.get("positions_m") or []) != steps + 1:
            problems.append(f"episode {e}: {len(demo.get('positions_m') or [])} rows of poses")
    report(not problems, p, "json cells", problems[0] if problems else
           f"{len(demos)} episodes of {steps + 1} steps, every cell the walk of the bag's poses", cmd)
    # The poses carry noise of noise_m per axis: off the truth by 1.25 of it on
    # average in the plane, and by less than 8 of it over a few thousand.
    noise = preset.noise_m
    far, mean = max(offsets, default=1.0), sum(offsets) / max(len(offsets), 1)
    report(far <= 8 * noise and mean <= 2 * noise, p, "json poses",
           f"off the truth by {mean * 1000:.2f} mm on average, {far * 1000:.1f} mm at most "
           f"(noise {noise * 1000:.1f} mm; allowed {2 * noise * 1000:.1f}, {8 * noise * 1000:.1f})", cmd)
    if not learn:
        return
    model = scratch / f"{p}_bc"
    cmd = [binary, "reconstruct", "--bag", bag, "--scenario", sampled, "--algo", "bc", "--seed", "1",
           "--out", model, *flags]
    code, _, err = run(cmd)
    report(code == 0, p, "reconstruct bc", f"exit {code} {last_line(err)}", cmd)


def write_mcap(path, preset, events, odom_robot=None):
    """`events` as one .mcap file written with the `mcap` library, every pose topic
    typed PoseStamped; with `odom_robot`, that robot's channel carries
    nav_msgs/Odometry's schema text and Odometry messages (the same poses)."""
    import numpy as np
    from mcap.writer import Writer as McapWriter
    store = fs.typestore(preset)
    m, t = fs.Messages(store), store.types
    with open(path, "wb") as f:
        w = McapWriter(f)
        w.start(profile="ros2", library="foreign_check")

        def schema(msgtype, definition_of=None):
            text, _ = store.generate_msgdef(definition_of or msgtype, ros_version=2)
            return w.register_schema(name=msgtype, encoding="ros2msg", data=text.encode())

        pose_schema = schema("geometry_msgs/msg/PoseStamped")
        odom_schema = schema("geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Odometry")
        channels = {}
        for i in range(preset.robots):
            sid = odom_schema if i == odom_robot else pose_schema
            channels[i] = w.register_channel(preset.topic(i), "cdr", sid, {"offered_qos_profiles": ""})
        marker = w.register_channel("/arena/episode", "cdr", schema("std_msgs/msg/UInt32"),
                                    {"offered_qos_profiles": ""})
        zeros = np.zeros(36)
        for ev in events:
            if ev[0] == "marker":
                w.add_message(marker, ev[1], m.cdr(m.UInt32(data=ev[2])), ev[1])
            if ev[0] != "poses":
                continue
            for i, p in enumerate(ev[2]):
                if i == odom_robot:
                    msg = t["nav_msgs/msg/Odometry"](
                        header=m.header(ev[1]), child_frame_id=preset.robot_names()[i],
                        pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=m.pose(*p), covariance=zeros),
                        twist=t["geometry_msgs/msg/TwistWithCovariance"](
                            twist=t["geometry_msgs/msg/Twist"](linear=m.Vec3(x=0.0, y=0.0, z=0.0),
                                                               angular=m.Vec3(x=0.0, y=0.0, z=0.0)),
                            covariance=zeros))
                else:
                    msg = m.pose_stamped(ev[1], p)
                w.add_message(channels[i], ev[1], m.cdr(msg), ev[1])
        w.finish()


def malformed(binary, scratch):
    """One complete episode written twice with the `mcap` library: honest (bag check
    must pass), and with /cf1/pose typed PoseStamped but carrying nav_msgs/Odometry's
    schema and data (bag check must fail without a panic, naming /cf1/pose)."""
    import random
    preset = fs.Preset("malformed", episodes=1, entities=False, controllers=("walker",))
    _, cells, _ = fs.fly(preset, 3)
    events, _ = fs.timeline(preset, cells, random.Random(4))
    folder = scratch / "malformed"
    folder.mkdir(parents=True)
    for name, odom in (("honest", None), ("odom_as_pose", 0)):
        path = folder / f"{name}.mcap"
        write_mcap(path, preset, events, odom)
        cmd = [binary, "bag", "check", path, "--scenario", "aggregation", "--json"]
        code, out, err = run(cmd)
        text = out + err
        if odom is None:
            kept = json.loads(out)["quality"]["episodes_kept"] if code == 0 else None
            report(code == 0 and kept == 1, "malformed", "control bag", f"exit {code}, "
                   f"episodes kept {kept} of 1 {last_line(err)}", cmd)
            continue
        panicked = code == 101 or "panicked" in text or "RUST_BACKTRACE" in text
        report(code != 0 and not panicked and "/cf1/pose" in text, "malformed", "bag check",
               f"exit {code} (want non-zero, not 101), /cf1/pose named: {'/cf1/pose' in text}; "
               f"{last_line(err) or last_line(out)}", cmd)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("swarmtwin")
    ap.add_argument("scratch")
    ap.add_argument("--presets", default=",".join(fs.PRESETS))
    ap.add_argument("--no-learn", action="store_true", help="skip reconstruct and eval")
    args = ap.parse_args()
    binary, scratch = str(Path(args.swarmtwin).resolve()), Path(args.scratch)
    scratch.mkdir(parents=True, exist_ok=True)
    started = time.time()
    for name in args.presets.split(","):
        t = time.time()
        bag, truth = fs.write(fs.PRESETS[name], scratch)
        if truth.get("continuous"):
            check_continuous(binary, bag, truth, scratch, not args.no_learn)
            print(f"     {name}: {time.time() - t:.1f} s", flush=True)
            continue
        problem, count = verify(bag.parent)
        if truth.get("refuse"):
            report(problem is None, name, "generator", problem or f"{count} messages read back")
            check_refused(binary, bag, truth, scratch)
            print(f"     {name}: {time.time() - t:.1f} s", flush=True)
            continue
        if not report(problem is None, name, "generator", problem or
                      f"{count} messages; mcap-ros2-support and rosbags read back every truth cell"):
            continue
        # The lab writes a scenario for its swarm with `scenario from-bag`,
        # pinning the arena it knows, and checks the bag with it.
        pinned = check_scenario(binary, bag, truth, scratch, not args.no_learn)
        if report(pinned is not None, name, "pinned scenario", str(pinned)):
            check_bag(binary, bag, truth, pinned)
            check_export(binary, bag, truth, scratch, pinned)
        check_strict(binary, bag, truth)
        print(f"     {name}: {time.time() - t:.1f} s", flush=True)
    malformed(binary, scratch)
    print(f"{'FAILED: ' + ', '.join(FAILURES) if FAILURES else 'all checks passed'} "
          f"({time.time() - started:.0f} s)")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
