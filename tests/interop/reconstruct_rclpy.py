"""rclpy (Fast DDS) watches `swarmtwin reconstruct --node` train and gets its model.

Usage: reconstruct_rclpy.py SWARMTWIN_BIN SCRATCH_DIR

Writes a pool bag of four expert episodes (`swarmtwin demos`), then starts
`reconstruct --node` on it (MA-GAIL, a budget of a few rollouts) while an rclpy
node subscribes to /reconstruct/status (diagnostic_msgs/DiagnosticArray,
reliable). The statuses must decode, name the run, carry the learner episodes
rising to the budget and end with phase `done` naming the model folder. A
second rclpy node, created only after that, subscribes to /reconstruct/model
(std_msgs/String) TRANSIENT_LOCAL and must still get the model folder, which
must hold the model card. The node must appear in the ROS graph as
`swarmtwin_reconstruct` and stop cleanly on SIGINT. Run it inside a
loopback-only network namespace.
"""

import json
import os
import subprocess
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

BUDGET = 192


def main() -> int:
    binary, scratch = sys.argv[1], sys.argv[2]
    bag = os.path.join(scratch, "pool")
    model = os.path.join(scratch, "model")
    subprocess.run([binary, "demos", "--scenario", "aggregation", "--policy", "expert",
                    "--count", "4", "--seed", "1", "--out", bag, "--json"],
                   check=True, stdout=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node("status_echo")
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
    statuses = []
    node.create_subscription(DiagnosticArray, "/reconstruct/status",
                             lambda m: statuses.extend(m.status), reliable)
    recon = subprocess.Popen(
        [binary, "reconstruct", "--node", "--linger", "60", "--bag", bag,
         "--scenario", "aggregation", "--algo", "ma-gail", "--episodes", str(BUDGET),
         "--demos", "4", "--seed", "3", "--out", model, "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    failures = []

    def phase(status):
        return {kv.key: kv.value for kv in status.values}.get("phase")

    deadline = time.time() + 60.0
    seen_node = False
    while time.time() < deadline and not (statuses and phase(statuses[-1]) == "done"):
        rclpy.spin_once(node, timeout_sec=0.05)
        seen_node = seen_node or "swarmtwin_reconstruct" in node.get_node_names()
    if not statuses:
        failures.append("no /reconstruct/status heard")
    elif phase(statuses[-1]) != "done":
        failures.append(f"no `done` status; the last said {statuses[-1].message!r}")
    values = [{kv.key: kv.value for kv in s.values} for s in statuses]
    for s, v in zip(statuses, values):
        if s.name != "swarmtwin_reconstruct: aggregation (ma-gail)":
            failures.append(f"status named {s.name!r}")
            break
        missing = [k for k in ("phase", "iteration", "learner_episodes", "budget_episodes",
                               "discriminator_accuracy", "behaviour_distance", "elapsed_s")
                   if k not in v]
        if missing:
            failures.append(f"status without {missing}: {v}")
            break
    episodes = [int(v["learner_episodes"]) for v in values if v.get("phase") == "training"]
    if len(episodes) < 2 or any(a >= b for a, b in zip(episodes, episodes[1:])):
        failures.append(f"learner episodes do not rise: {episodes}")
    done_model = values[-1].get("model") if values else None
    if done_model != os.path.realpath(model):
        failures.append(f"the done status names {done_model!r}, not {os.path.realpath(model)!r}")
    if not seen_node:
        failures.append("swarmtwin_reconstruct is not in the ROS graph")

    # A late subscriber, on a node created after the announcement.
    late = rclpy.create_node("late_listener")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         history=HistoryPolicy.KEEP_LAST)
    announced = []
    late.create_subscription(String, "/reconstruct/model", lambda m: announced.append(m.data),
                             latched)
    deadline = time.time() + 20.0
    while time.time() < deadline and not announced:
        rclpy.spin_once(late, timeout_sec=0.05)
    if not announced:
        failures.append("a late TRANSIENT_LOCAL subscriber never got /reconstruct/model")
    elif announced[0] != os.path.realpath(model):
        failures.append(f"/reconstruct/model said {announced[0]!r}")
    elif not os.path.isfile(os.path.join(announced[0], "card.json")):
        failures.append(f"no card.json in {announced[0]}")
    node.destroy_node()
    late.destroy_node()
    rclpy.shutdown()

    recon.send_signal(2)
    out, err = recon.communicate(timeout=20)
    log = err.decode(errors="replace")
    if recon.returncode != 0:
        failures.append(f"reconstruct --node exited {recon.returncode}")
    else:
        report = json.loads(out.decode())
        if report["episodes"] < BUDGET:
            failures.append(f"trained {report['episodes']} of {BUDGET} learner episodes")
    if failures:
        print("FAIL", failures, log[-2000:])
        return 1
    print(f"ok: rclpy heard {len(statuses)} statuses ({episodes[0]} to {episodes[-1]} learner "
          f"episodes, then done); a late TRANSIENT_LOCAL subscriber got {announced[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
