"""rclpy publishers posing as three robots are recorded by `swarmtwin observe`.

Usage: observe_rclpy.py SWARMTWIN_BIN SCRATCH_DIR

Three rclpy (Fast DDS) publishers send /cf1../cf3/pose (reliable) at 20 Hz for 8 s,
a fourth sends /cf4/pose best effort, and one pose in every 20 of /cf3 is NaN.
The observer records for 12 s. The bag must decode with the Python
`mcap-ros2-support` reader (independent of our code): every recorded pose is one
that was sent, in frame `world`, with the header stamp as publish time; the NaN
poses are counted and absent; /cf4 is recorded best effort (QoS matched to its
publisher, as rosbag2 does). The observer must appear in the ROS graph as
`swarmtwin_observer`. Run it inside a loopback-only network namespace.
"""

import json
import math
import os
import subprocess
import sys
import time

import rclpy
from geometry_msgs.msg import PoseStamped
from mcap_ros2.reader import read_ros2_messages
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def main() -> int:
    binary, scratch = sys.argv[1], sys.argv[2]
    bag = os.path.join(scratch, "rclpy_bag")
    observer = subprocess.Popen(
        [binary, "observe", "--out", bag, "--duration", "12", "--json", "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    rclpy.init()
    node = rclpy.create_node("fake_mocap")
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
    pubs = {i: node.create_publisher(PoseStamped, f"/cf{i}/pose", reliable) for i in (1, 2, 3)}
    pubs[4] = node.create_publisher(PoseStamped, "/cf4/pose", best_effort)
    sent = {i: {} for i in pubs}
    nan_sent = 0
    start = time.time()
    k = 0
    seen_observer = False
    while time.time() - start < 8.0:
        now = node.get_clock().now().to_msg()
        for i, pub in pubs.items():
            m = PoseStamped()
            m.header.frame_id = "world"
            m.header.stamp = now
            m.pose.position.x = 0.1 * i
            m.pose.position.y = 0.001 * k
            m.pose.position.z = 0.5
            m.pose.orientation.w = 1.0
            if i == 3 and k % 20 == 10:
                m.pose.position.x = math.nan
                nan_sent += 1
            else:
                sent[i][round(m.pose.position.y, 6)] = now.sec * 10**9 + now.nanosec
            pub.publish(m)
        k += 1
        if not seen_observer and "swarmtwin_observer" in node.get_node_names():
            seen_observer = True
        rclpy.spin_once(node, timeout_sec=0.0)
        time.sleep(0.05)
    node.destroy_node()
    rclpy.shutdown()
    out, err = observer.communicate(timeout=30)
    failures = []
    if observer.returncode != 0:
        failures.append(f"observer exited {observer.returncode}")
    try:
        summary = json.loads(out.decode().strip().splitlines()[-1])
    except (ValueError, IndexError):
        summary = {"topics": []}
        failures.append(f"no JSON summary: {out[-500:]!r}")
    topics = {t["topic"]: t for t in summary["topics"]}
    got = {i: {} for i in pubs}
    for m in read_ros2_messages(os.path.join(bag, "rclpy_bag_0.mcap")):
        name = m.channel.topic
        i = int(name[3:name.index("/", 1)])
        p = m.ros_msg.pose.position
        stamp = m.ros_msg.header.stamp.sec * 10**9 + m.ros_msg.header.stamp.nanosec
        if m.ros_msg.header.frame_id != "world":
            failures.append(f"{name}: frame {m.ros_msg.header.frame_id}")
        if m.publish_time_ns != stamp:
            failures.append(f"{name}: publish time {m.publish_time_ns} is not the stamp {stamp}")
        if not math.isfinite(p.x):
            failures.append(f"{name}: a NaN pose reached the bag")
        got[i][round(p.y, 6)] = stamp
    for i in pubs:
        extra = set(got[i]) - set(sent[i])
        if extra:
            failures.append(f"/cf{i}/pose: {len(extra)} recorded poses were never sent")
        for y, stamp in got[i].items():
            if y in sent[i] and sent[i][y] != stamp:
                failures.append(f"/cf{i}/pose: pose {y} has stamp {stamp}, sent {sent[i][y]}")
                break
        # Fast DDS to RustDDS loses the first second or so; the rest must arrive.
        if len(got[i]) < 0.6 * len(sent[i]):
            failures.append(f"/cf{i}/pose: {len(got[i])} of {len(sent[i])} recorded")
    t3 = topics.get("/cf3/pose", {})
    if t3.get("rejected_non_finite", 0) < nan_sent // 2:
        failures.append(f"/cf3/pose: {t3.get('rejected_non_finite')} NaN poses counted, {nan_sent} sent")
    if topics.get("/cf4/pose", {}).get("reliability") != "best_effort":
        failures.append(f"/cf4/pose recorded as {topics.get('/cf4/pose')}")
    if topics.get("/cf1/pose", {}).get("reliability") != "reliable":
        failures.append(f"/cf1/pose recorded as {topics.get('/cf1/pose')}")
    if not seen_observer:
        failures.append("swarmtwin_observer not in rclpy's node names")
    counts = {i: len(v) for i, v in got.items()}
    if failures:
        print("FAIL", counts, failures[:10], err.decode(errors="replace")[-2000:])
        return 1
    print(f"ok: observer recorded {counts} of {[len(v) for v in sent.values()]} rclpy poses, "
          f"rejected {t3['rejected_non_finite']} NaN, /cf4 best effort; mcap-ros2-support decoded the bag")
    return 0


if __name__ == "__main__":
    sys.exit(main())
