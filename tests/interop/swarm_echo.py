"""Our `ros2 topic echo`: an rclpy (Fast DDS) subscriber hears `swarmtwin swarm`.

Usage: swarm_echo.py SWARMTWIN_BIN

Starts the swarm (aggregation, time scale 20) and subscribes to /cf1../cf3/pose,
/arena/entities and /arena/episode with rclpy for up to 20 s; checks that poses
arrive from every robot in frame `world`, inside the 3 m arena, with increasing
stamps, that drones climb to the 0.5 m hover height, and that the latched arena
topics reach a late subscriber, and that the node shows in the ROS graph as
`swarmtwin_swarm` (our `ros2 node list`). Run it inside a loopback-only network namespace.
"""

import subprocess
import sys
import time

import rclpy
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt32


def main() -> int:
    binary = sys.argv[1]
    swarm = subprocess.Popen(
        [binary, "swarm", "--scenario", "aggregation", "--episodes", "2",
         "--time-scale", "20", "--seed", "3", "--quiet"],
        stderr=subprocess.PIPE,
    )
    # Subscribe late on purpose: the latched topics must still arrive.
    time.sleep(1.0)
    rclpy.init()
    node = rclpy.create_node("swarm_echo")
    reliable = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
    poses = {i: [] for i in (1, 2, 3)}
    arena = {"entities": None, "episodes": []}
    for i in poses:
        node.create_subscription(PoseStamped, f"/cf{i}/pose", lambda m, i=i: poses[i].append(m), reliable)
    node.create_subscription(PoseArray, "/arena/entities", lambda m: arena.__setitem__("entities", m), latched)
    node.create_subscription(UInt32, "/arena/episode", lambda m: arena["episodes"].append(m.data), latched)
    deadline = time.time() + 20.0
    names = set()
    while time.time() < deadline and min(len(v) for v in poses.values()) < 400:
        rclpy.spin_once(node, timeout_sec=0.1)
        names.update(node.get_node_names())
    swarm.terminate()
    _, err = swarm.communicate(timeout=20)
    node.destroy_node()
    rclpy.shutdown()

    failures = []
    for i, msgs in poses.items():
        if len(msgs) < 100:
            failures.append(f"/cf{i}/pose: {len(msgs)} messages")
            continue
        if any(m.header.frame_id != "world" for m in msgs):
            failures.append(f"/cf{i}/pose: a frame other than world")
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs]
        if any(b <= a for a, b in zip(stamps, stamps[1:])):
            failures.append(f"/cf{i}/pose: stamps not increasing")
        xs = [m.pose.position.x for m in msgs]
        ys = [m.pose.position.y for m in msgs]
        zs = [m.pose.position.z for m in msgs]
        if not all(0.0 <= v <= 3.0 for v in xs + ys):
            failures.append(f"/cf{i}/pose: outside the 3 m arena")
        if max(zs) < 0.45 or max(zs) > 0.55:
            failures.append(f"/cf{i}/pose: highest z {max(zs):.3f}, not the 0.5 m hover height")
        # 20 Hz of simulated time: stamps 50 ms apart.
        gaps = sorted(b - a for a, b in zip(stamps, stamps[1:]))
        if abs(gaps[len(gaps) // 2] - 50_000_000) > 1_000_000:
            failures.append(f"/cf{i}/pose: median stamp gap {gaps[len(gaps) // 2]} ns")
    if "swarmtwin_swarm" not in names:
        failures.append(f"swarmtwin_swarm not among rclpy's node names {sorted(names)}")
    e = arena["entities"]
    if e is None or len(e.poses) != 2:
        failures.append(f"/arena/entities: {e}")
    if not arena["episodes"]:
        failures.append("/arena/episode: nothing (latched, so a late subscriber must get it)")
    counts = {i: len(v) for i, v in poses.items()}
    if failures:
        print("FAIL", counts, failures, err.decode(errors="replace")[-2000:])
        return 1
    print(f"ok: rclpy heard {counts} poses, entities {len(e.poses)}, episodes {arena['episodes']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
