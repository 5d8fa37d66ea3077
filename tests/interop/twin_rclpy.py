"""rclpy goal poses move `swarmtwin twin`; NaN and out-of-fence goals are handled;
goals from a node that may not command the twin are ignored.

Usage: twin_rclpy.py SWARMTWIN_BIN

Starts the twin (aggregation, real time) and, from rclpy (Fast DDS), sends
/twin/cf1/goal_pose to (1.65, 1.65, 0.5) at 10 Hz, with a NaN goal and one far
outside the geofence now and then, while listening to /twin/cf1/pose. The drone
must end within 5 cm of the goal; the twin must log the NaN goals as rejected and
the far ones as clamped, and keep flying. A second rclpy node, `/intruder`, sends
goals to the opposite corner on the same topic all along: the twin (started with
`--commander /goal_sender`) must ignore and log them. Then the goals stop: the
drone must hold where it is. rclpy's graph (`get_publishers_info_by_topic`,
`get_subscriptions_info_by_topic`, what `ros2 topic info -v` prints) must show the
twin's pose writer and goal readers with their type's RIHS01 hash, the one in the
installed type description, as rclpy's own endpoints show it, rather than INVALID.
Run it inside a loopback-only network namespace.
"""

import json
import math
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

import rclpy
from geometry_msgs.msg import PoseArray, PoseStamped
from rcl_interfaces.msg import Log, ParameterEvent
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def type_hash_of(msg_type) -> str:
    """The RIHS01 hash of `msg_type`, from its installed type description."""
    pkg = msg_type.__module__.split(".")[0]
    desc = Path(sysconfig.get_paths()["data"]) / "share" / pkg / "msg" / f"{msg_type.__name__}.json"
    return json.loads(desc.read_text())["type_hashes"][0]["hash_string"]


def type_hash_failures(node) -> list:
    """Where rclpy's graph shows an endpoint of the twin (or, as a control, of
    our own goal_sender) without its type's hash."""
    failures = []
    for topic, endpoints, msg_type, owner in (
            ("/twin/cf1/pose", node.get_publishers_info_by_topic, PoseStamped, "swarmtwin_twin"),
            ("/twin/cf1/goal_pose", node.get_subscriptions_info_by_topic, PoseStamped,
             "swarmtwin_twin"),
            ("/twin/goals", node.get_subscriptions_info_by_topic, PoseArray, "swarmtwin_twin"),
            # The endpoints every ROS node has, which ros2-client makes itself.
            ("/rosout", node.get_publishers_info_by_topic, Log, "swarmtwin_twin"),
            ("/parameter_events", node.get_publishers_info_by_topic, ParameterEvent,
             "swarmtwin_twin"),
            ("/twin/cf1/goal_pose", node.get_publishers_info_by_topic, PoseStamped, "goal_sender")):
        want = type_hash_of(msg_type)
        found = [e for e in endpoints(topic) if e.node_name == owner]
        if not found:
            failures.append(f"{topic}: no endpoint of {owner} in rclpy's graph")
        for e in found:
            if str(e.topic_type_hash) != want:
                failures.append(f"{topic}: {owner}'s endpoint shows type hash "
                                f"{e.topic_type_hash}, not {want}")
    return failures


def main() -> int:
    binary = sys.argv[1]
    twin = subprocess.Popen([binary, "twin", "--scenario", "aggregation", "--seed", "2",
                             "--commander", "/goal_sender"], stderr=subprocess.PIPE)
    rclpy.init()
    node = rclpy.create_node("goal_sender")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
    pub = node.create_publisher(PoseStamped, "/twin/cf1/goal_pose", qos)
    intruder = rclpy.create_node("intruder")
    rogue = intruder.create_publisher(PoseStamped, "/twin/cf1/goal_pose", qos)
    poses = []
    node.create_subscription(PoseStamped, "/twin/cf1/pose", lambda m: poses.append(m), qos)
    goal = (1.65, 1.65, 0.5)
    start = time.time()
    k = 0
    while time.time() - start < 14.0:
        m = PoseStamped()
        m.header.frame_id = "world"
        m.header.stamp = node.get_clock().now().to_msg()
        m.pose.position.x, m.pose.position.y, m.pose.position.z = goal
        m.pose.orientation.w = 1.0
        if k % 25 == 12:
            m.pose.position.x = math.nan
        elif k % 25 == 20:
            m.pose.position.x = 40.0
        # Keep the drone's goal on target after an out-of-fence one.
        pub.publish(m)
        if k % 25 == 20:
            m.pose.position.x = goal[0]
            pub.publish(m)
        r = PoseStamped()
        r.header = m.header
        r.pose.position.x, r.pose.position.y, r.pose.position.z = 0.45, 2.55, 0.5
        r.pose.orientation.w = 1.0
        rogue.publish(r)
        k += 1
        end = time.time() + 0.1
        while time.time() < end:
            rclpy.spin_once(node, timeout_sec=0.02)
    reached = poses[-1].pose.position if poses else None
    # Goals stop: within the watchdog the drone holds where it is.
    end = time.time() + 3.0
    while time.time() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    held = poses[-1].pose.position if poses else None
    hash_failures = type_hash_failures(node)
    node.destroy_node()
    intruder.destroy_node()
    rclpy.shutdown()
    twin.send_signal(2)
    _, err = twin.communicate(timeout=20)
    log = err.decode(errors="replace")
    failures = hash_failures
    if reached is None:
        failures.append("no /twin/cf1/pose heard")
    else:
        d = math.dist((reached.x, reached.y, reached.z), goal)
        if d > 0.05:
            failures.append(f"cf1 ended {d:.3f} m from its goal: {reached}")
        if math.dist((held.x, held.y), (reached.x, reached.y)) > 0.05:
            failures.append(f"cf1 drifted after the goals stopped: {reached} -> {held}")
    if "rejected a goal for cf1" not in log:
        failures.append("the NaN goals were not logged as rejected")
    if "outside the geofence" not in log:
        failures.append("the far goal was not logged as clamped")
    if "ignored a goal for cf1 from /intruder" not in log:
        failures.append("the intruder's goals were not logged as ignored")
    if "holding" not in log:
        failures.append("the watchdog did not log a hold")
    if twin.returncode != 0:
        failures.append(f"twin exited {twin.returncode}")
    if failures:
        print("FAIL", failures, log[-2000:])
        return 1
    print(f"ok: rclpy goals moved the twin to {reached.x:.3f}, {reached.y:.3f}, {reached.z:.3f}; "
          "NaN goals rejected, far goals clamped, the intruder ignored, hold on silence; "
          "the twin's endpoints show their type hashes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
