#!/usr/bin/env python3
"""Independent readers and writers against swarmtwin's bags (run by .ci/run).

1. The Python `mcap` + `mcap-ros2-support` decode every message of a bag written
   by `swarmtwin demos`, to the same count per topic as `swarmtwin bag info`, and
   the poses decode to the values swarmtwin wrote (cell centres at the samples).
2. `rosbags` opens the bag folder and deserialises every message.
3. `rosbags` writes the same trajectories twice, as PoseStamped on /cf1..3/pose
   and as TFMessage on /tf; `swarmtwin bag check` ingests all three bags into the
   same demonstrations (same digest).

Usage: bags_interop.py SWARMTWIN_BINARY WORK_DIR
"""

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore


def run(binary, *args):
    out = subprocess.run([binary, *args], capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"swarmtwin {' '.join(args)} failed ({out.returncode}): {out.stderr}")
    return out.stdout


def main():
    binary, work = sys.argv[1], Path(sys.argv[2])
    work.mkdir(parents=True, exist_ok=True)
    ours = work / "ours"
    run(binary, "demos", "--scenario", "homing", "--policy", "expert", "--count", "3",
        "--seed", "5", "--out", str(ours))
    info = json.loads(run(binary, "bag", "info", str(ours), "--json"))
    counts = {t["topic"]: t["count"] for t in info["topics"]}

    # 1. mcap + mcap-ros2-support.
    seen = Counter()
    first_pose = None
    for f in sorted(ours.glob("*.mcap")):
        with f.open("rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages():
                seen[channel.topic] += 1
                assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
                if channel.topic == "/cf1/pose" and first_pose is None:
                    first_pose = decoded
    assert dict(seen) == counts, f"mcap-ros2-support counted {dict(seen)}, bag info {counts}"
    assert sum(seen.values()) == info["messages"]
    # The first sample is the drone on the ground at its start cell's centre.
    x, y = first_pose.pose.position.x, first_pose.pose.position.y
    assert abs((x / 0.3) % 1 - 0.5) < 1e-6 and abs((y / 0.3) % 1 - 0.5) < 1e-6, (x, y)
    assert first_pose.header.frame_id == "world"
    print(f"mcap-ros2-support: {sum(seen.values())} messages on {len(seen)} topics, as bag info says")

    # 2. rosbags reads every message.
    store = get_typestore(Stores.ROS2_KILTED)
    poses = []  # (topic, timestamp, msg)
    other = []
    with AnyReader([ours], default_typestore=store) as reader:
        total = 0
        for conn, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            total += 1
            (poses if conn.topic.endswith("/pose") else other).append((conn.topic, conn.msgtype, timestamp, msg))
        assert total == info["messages"], f"rosbags read {total} of {info['messages']}"
    print(f"rosbags: read and deserialised all {total} messages")

    # 3. rosbags writes the same trajectories, as poses and as /tf.
    Pose = store.types["geometry_msgs/msg/PoseStamped"]
    TF = store.types["tf2_msgs/msg/TFMessage"]
    TS = store.types["geometry_msgs/msg/TransformStamped"]
    Transform = store.types["geometry_msgs/msg/Transform"]
    Vec3 = store.types["geometry_msgs/msg/Vector3"]
    Quat = store.types["geometry_msgs/msg/Quaternion"]
    for kind in ("poses", "tf"):
        path = work / f"rosbags_{kind}"
        with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            conns = {}

            def conn(topic, msgtype):
                if topic not in conns:
                    conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
                return conns[topic]

            events = sorted(
                [(t, 0, topic, mt, m) for topic, mt, t, m in other]
                + [(t, 1, topic, mt, m) for topic, mt, t, m in poses]
            )
            pending_tf = {}
            for t, _, topic, msgtype, msg in events:
                if msgtype != "geometry_msgs/msg/PoseStamped":
                    writer.write(conn(topic, msgtype), t, store.serialize_cdr(msg, msgtype))
                elif kind == "poses":
                    copy = Pose(header=msg.header, pose=msg.pose)
                    writer.write(conn(topic, msgtype), t, store.serialize_cdr(copy, msgtype))
                else:
                    robot = topic.split("/")[1]
                    p = msg.pose.position
                    pending_tf.setdefault(t, []).append(TS(
                        header=msg.header, child_frame_id=robot,
                        transform=Transform(translation=Vec3(x=p.x, y=p.y, z=p.z),
                                            rotation=Quat(x=0.0, y=0.0, z=0.0, w=1.0))))
                    if len(pending_tf[t]) == 3:
                        writer.write(conn("/tf", "tf2_msgs/msg/TFMessage"), t,
                                     store.serialize_cdr(TF(transforms=pending_tf.pop(t)),
                                                         "tf2_msgs/msg/TFMessage"))

    def check(path, *extra):
        return json.loads(run(binary, "bag", "check", str(path), "--scenario", "homing", "--json", *extra))

    a = check(ours)
    b = check(work / "rosbags_poses")
    c = check(work / "rosbags_tf", "--tf", "cf*")
    assert a["demonstrations"] == 3, a
    for other_report in (b, c):
        assert other_report["demonstrations_digest"] == a["demonstrations_digest"], (a, other_report)
    print("ingestion: our bag, a rosbags PoseStamped bag and a rosbags /tf bag give the same 3 demonstrations")


if __name__ == "__main__":
    main()
