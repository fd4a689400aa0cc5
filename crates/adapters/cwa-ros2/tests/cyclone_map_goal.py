"""Cyclone DDS plays map_server and RViz for `cwa ros2`, as a ROS 2 system
would: nav_msgs/OccupancyGrid on rt/map (reliable, transient local, keep
last 1: map_server's QoS) and geometry_msgs/PoseStamped on rt/goal_pose
(RViz's "2D Goal Pose"), with the ROS 2 type names
(`nav_msgs::msg::dds_::OccupancyGrid_`, ...). It reads rt/diagnostics and
prints a JSON summary of what the node said last about the map and the plan.

The map is read from a map_server YAML and its PGM here, in Python, as
map_server reads it (trinary: p = (255 - shade) / 255 with negate 0;
occupied above occupied_thresh, free below free_thresh, else unknown; the
image's bottom row is the grid's row 0).

Timeline (seconds after the start):
  3.0  a goal beside the bed, before any map (to be refused: no map yet)
  4.0  the map in frame "odom" (to be refused: a foreign frame)
  5.0  the map in "map"
  6.0  the map in "odom" again (to be refused, the old map kept)
  7.0  a goal in the corridor's wall (to be refused: occupied)
  8.0  the goal beside the bed (to be planned)

Usage: python3 cyclone_map_goal.py MAP.yaml SECONDS GOAL_X GOAL_Y GOAL_YAW_DEG
"""

import json
import math
import os
import sys
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from ros_msgs import Time_, Header_, Point_, Quaternion_, Pose_, PoseStamped_, MapMetaData_, OccupancyGrid_, KeyValue_, DiagnosticStatus_, DiagnosticArray_


def stamp():
    t = time.time()
    return Time_(sec=int(t), nanosec=int((t % 1) * 1e9))


def read_yaml(path):
    """The few keys of a map_server YAML (flat `key: value` lines)."""
    meta = {}
    for line in open(path):
        line = line.split("#", 1)[0].strip()
        if ":" in line:
            k, v = line.split(":", 1)
            meta[k.strip()] = v.strip()
    origin = [float(a) for a in meta["origin"].strip("[]").split(",")]
    return {
        "image": os.path.join(os.path.dirname(path), meta["image"]),
        "resolution": float(meta["resolution"]),
        "origin": origin,
        "negate": meta.get("negate", "0") in ("1", "true"),
        "occupied_thresh": float(meta["occupied_thresh"]),
        "free_thresh": float(meta["free_thresh"]),
    }


def read_pgm(path):
    """A binary PGM (P5, maxval 255): width, height, rows top first."""
    b = open(path, "rb").read()
    fields, i = [], 0
    while len(fields) < 4:
        while b[i:i + 1].isspace():
            i += 1
        if b[i:i + 1] == b"#":
            while b[i:i + 1] != b"\n":
                i += 1
            continue
        j = i
        while not b[j:j + 1].isspace():
            j += 1
        fields.append(b[i:j])
        i = j
    assert fields[0] == b"P5" and int(fields[3]) == 255, fields
    w, h = int(fields[1]), int(fields[2])
    px = b[i + 1:i + 1 + w * h]
    assert len(px) == w * h
    return w, h, px


def ward_grid(yaml_path, frame):
    m = read_yaml(yaml_path)
    w, h, px = read_pgm(m["image"])
    data = [0] * (w * h)
    for y in range(h):
        for x in range(w):
            shade = px[y * w + x]
            p = shade / 255.0 if m["negate"] else (255 - shade) / 255.0
            occ = 100 if p > m["occupied_thresh"] else (0 if p < m["free_thresh"] else -1)
            data[(h - 1 - y) * w + x] = occ
    ox, oy, oyaw = m["origin"]
    return OccupancyGrid_(
        header=Header_(stamp=stamp(), frame_id=frame),
        info=MapMetaData_(
            map_load_time=stamp(),
            resolution=m["resolution"],
            width=w,
            height=h,
            origin=Pose_(
                position=Point_(x=ox, y=oy, z=0.0),
                orientation=Quaternion_(x=0.0, y=0.0, z=math.sin(oyaw / 2), w=math.cos(oyaw / 2)),
            ),
        ),
        data=data,
    )


def goal(x, y, yaw_deg):
    h = math.radians(yaw_deg) / 2
    return PoseStamped_(
        header=Header_(stamp=stamp(), frame_id="map"),
        pose=Pose_(position=Point_(x=x, y=y, z=0.0),
                   orientation=Quaternion_(x=0.0, y=0.0, z=math.sin(h), w=math.cos(h))),
    )


def main():
    yaml_path = sys.argv[1]
    seconds = float(sys.argv[2])
    gx, gy, gyaw = (float(a) for a in sys.argv[3:6])
    dp = DomainParticipant(0)
    latched = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(1),
    )
    map_writer = DataWriter(dp, Topic(dp, "rt/map", OccupancyGrid_), qos=latched)
    goal_writer = DataWriter(dp, Topic(dp, "rt/goal_pose", PoseStamped_),
                             qos=Qos(Policy.Reliability.Reliable(duration(seconds=1))))
    diag_reader = DataReader(dp, Topic(dp, "rt/diagnostics", DiagnosticArray_),
                             qos=Qos(Policy.Reliability.Reliable(duration(seconds=1))))
    in_map = ward_grid(yaml_path, "map")
    in_odom = ward_grid(yaml_path, "odom")
    events = [
        (3.0, "goal before the map", lambda: goal_writer.write(goal(gx, gy, gyaw))),
        (4.0, "map in odom", lambda: map_writer.write(in_odom)),
        (5.0, "map in map", lambda: map_writer.write(in_map)),
        (6.0, "map in odom again", lambda: map_writer.write(in_odom)),
        (7.0, "goal in the wall", lambda: goal_writer.write(goal(3.0, 2.55, 0.0))),
        (8.0, "goal", lambda: goal_writer.write(goal(gx, gy, gyaw))),
    ]
    sent = []
    seen = {}
    plans = []
    start = time.monotonic()
    while time.monotonic() - start < seconds:
        t = time.monotonic() - start
        while events and events[0][0] <= t:
            _, what, act = events.pop(0)
            act()
            sent.append(what)
            print(f"cyclone: {what} sent at {t:.2f} s", file=sys.stderr, flush=True)
        for s in diag_reader.take(N=100):
            if isinstance(s, DiagnosticArray_):
                for st in s.status:
                    for kv in st.values:
                        seen[kv.key] = kv.value
                    plan = seen.get("plan", "")
                    if not plans or plans[-1] != plan:
                        plans.append(plan)
        time.sleep(0.02)
    print(json.dumps({"sent": sent, "diagnostics": seen, "plans": plans}, indent=1, ensure_ascii=False))


if __name__ == "__main__":
    main()
