#!/usr/bin/env python3
"""A live foreign swarm on rclpy (Fast DDS), recorded by `swarmtwin observe`.

The controllers and motion profile of `foreign_swarms.py` fly the `live4` preset
(control period 4 s, no take-off, 20 Hz poses, three episodes of 50 steps with
`/arena/episode` markers and `/arena/entities`, 2 s pauses) at 20x real time:
header stamps carry simulated time, as swarmtwin's own swarm does. The publishers
wait until the observer has matched every topic (Fast DDS to RustDDS delivers the
first samples late) before the first episode. Then:

- `bag check --json` finds the control period (1 %) and phase (0.1 s), no gaps,
  every episode found and kept;
- `bag export` (CSV and JSON) gives exactly the cells the publishers flew;
- mcap-ros2-support decodes every recorded pose, each one that was sent.

Run it inside a loopback-only network namespace (`/work/shared/tools/netns` or
`unshare -n`), like the other rclpy checks.

Usage: foreign_rclpy.py SWARMTWIN SCRATCH [--time-scale X]
"""

import argparse
import json
import random
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from geometry_msgs.msg import Pose, PoseArray, PoseStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt32

sys.path.insert(0, str(Path(__file__).resolve().parent))
import foreign_check as fc  # noqa: E402
import foreign_swarms as fs  # noqa: E402

LIVE = fs.Preset("live4", period_s=4.0, takeoff_s=0.0, pause_s=2.0,
                 controllers=("gatherer", "walker", "homing"),
                 description="live: period 4 s, no take-off, markers and entities, 2 s pauses")


def qos(latched):
    return QoSProfile(depth=1 if latched else 10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
                      history=HistoryPolicy.KEEP_LAST)


def stamp(msg, ns):
    msg.header.frame_id = "world"
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 10**9, ns % 10**9
    return msg


def pose(x, y, z):
    p = Pose()
    p.position.x, p.position.y, p.position.z = float(x), float(y), float(z)
    p.orientation.w = 1.0
    return p


def wait_matched(node, pubs, timeout_s=20.0):
    """Spins until every publisher has a subscriber; returns the seconds it took."""
    t = time.time()
    while time.time() - t < timeout_s:
        if all(p.get_subscription_count() > 0 for p in pubs):
            return time.time() - t
        rclpy.spin_once(node, timeout_sec=0.05)
    return None


def publish(node, events, scale, stamp0, pause_s):
    """Publishes `events` (foreign_swarms.timeline) at `scale` x real time; markers and
    entities half a pause before their episode's first pose. Returns the poses sent
    per robot as {stamp: (x, y)} and the publishing lag's maximum in wall seconds."""
    marker = node.create_publisher(UInt32, "/arena/episode", qos(True))
    entities = node.create_publisher(PoseArray, "/arena/entities", qos(True))
    poses = [node.create_publisher(PoseStamped, LIVE.topic(i), qos(False)) for i in range(LIVE.robots)]
    matched = wait_matched(node, [*poses, marker, entities])
    if matched is None:
        return None, None
    time.sleep(2.0)  # the observer's readers settle before the first sample
    sent, lag = [{} for _ in poses], 0.0
    wall0 = time.time() + pause_s / scale
    for ev in events:
        sim_s = (ev[1] - fs.BAG_START_NS) / 1e9
        if ev[0] != "poses":
            sim_s -= pause_s / 2
        due = wall0 + sim_s / scale
        now = time.time()
        if due > now:
            time.sleep(due - now)
        else:
            lag = max(lag, now - due)
        ns = stamp0 + ev[1] - fs.BAG_START_NS
        if ev[0] == "marker":
            marker.publish(UInt32(data=ev[2]))
        elif ev[0] == "entities":
            array = stamp(PoseArray(), ns)
            array.poses = [pose(*fs.centre(c), fs.HOVER_M) for c in fs.ENTITY_CELLS]
            entities.publish(array)
        else:
            for i, p in enumerate(ev[2]):
                poses[i].publish(stamp(PoseStamped(pose=pose(*p)), ns))
                sent[i][ns] = (p[0], p[1])
    time.sleep(0.5)
    return sent, lag


def recorded(bag):
    """Per topic, {stamp: (x, y)} of every pose in the bag (mcap-ros2-support)."""
    from mcap_ros2.reader import read_ros2_messages
    got = {}
    for f in sorted(Path(bag).glob("*.mcap")):
        for m in read_ros2_messages(str(f)):
            if m.channel.topic.endswith("/pose"):
                s = m.ros_msg.header.stamp
                p = m.ros_msg.pose.position
                got.setdefault(m.channel.topic, {})[s.sec * 10**9 + s.nanosec] = (p.x, p.y)
    return got


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("swarmtwin")
    ap.add_argument("scratch")
    ap.add_argument("--time-scale", type=float, default=20.0)
    args = ap.parse_args()
    started = time.time()
    binary, scratch = str(Path(args.swarmtwin).resolve()), Path(args.scratch)
    folder = scratch / LIVE.name
    folder.mkdir(parents=True, exist_ok=False)
    bag = folder / "bag"
    kinds, cells, actions = fs.fly(LIVE, 11)
    events, starts = fs.timeline(LIVE, cells, random.Random(12))
    sim_total = (events[-1][1] - fs.BAG_START_NS) / 1e9 + LIVE.pause_s
    duration = 12 + sim_total / args.time_scale
    observer = subprocess.Popen([binary, "observe", "--out", str(bag), "--duration", f"{duration:.1f}",
                                 "--json", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    rclpy.init()
    node = rclpy.create_node("foreign_swarm")
    stamp0 = time.time_ns()
    sent, lag = publish(node, events, args.time_scale, stamp0, LIVE.pause_s)
    node.destroy_node()
    rclpy.shutdown()
    out, err = observer.communicate(timeout=duration + 60)
    if not fc.report(sent is not None, LIVE.name, "discovery", "observer matched every topic"):
        return 1
    fc.report(observer.returncode == 0, LIVE.name, "observe", f"exit {observer.returncode} "
              f"{fc.last_line(err.decode(errors='replace'))}; recorded {duration:.0f} s, publisher lag "
              f"at most {lag:.3f} s wall")
    truth = fs.truth_of(LIVE, 11, kinds, cells, actions, [stamp0 + s - fs.BAG_START_NS for s in starts])
    (folder / "truth.json").write_text(json.dumps(truth, indent=1))
    got = recorded(bag)
    for i in range(LIVE.robots):
        topic = LIVE.topic(i)
        mine = got.get(topic, {})
        wrong = [s for s, p in mine.items() if s not in sent[i] or max(
            abs(a - b) for a, b in zip(p, sent[i][s])) > 1e-9]
        fc.report(not wrong and len(mine) >= 0.98 * len(sent[i]), LIVE.name, f"{topic}",
                  f"{len(mine)} of {len(sent[i])} poses recorded, {len(wrong)} never sent")
    pinned = fc.check_scenario(binary, bag, truth, folder, False)
    if fc.report(pinned is not None, LIVE.name, "pinned scenario", str(pinned)):
        fc.check_bag(binary, bag, truth, pinned)
        fc.check_export(binary, bag, truth, folder, pinned)
    fc.check_strict(binary, bag, truth)
    print(f"{'FAILED: ' + ', '.join(fc.FAILURES) if fc.FAILURES else 'all checks passed'} "
          f"({time.time() - started:.0f} s)")
    return 1 if fc.FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
