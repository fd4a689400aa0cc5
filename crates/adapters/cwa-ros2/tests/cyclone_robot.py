"""Cyclone DDS plays the robot for `cwa ros2`, as a real ROS 2
system would (any RMW speaks this DDS): the ROS 2 type names
(`geometry_msgs::msg::dds_::Twist_`, ...) and topic prefix (`rt/`).

It publishes nav_msgs/Odometry on rt/odom (the unicycle integrated from the
cmd_vel it reads) and sensor_msgs/Joy on rt/joy (neutral for 1 s, for the
switch-on inhibit, then the deadman held and the forward axis at 0.5), reads
geometry_msgs/Twist on rt/cmd_vel, and prints a JSON summary. At 3 s it
sends one Odometry and one Joy with a NaN (which cwa must ignore and
report); from ODOM_STOP_S on it sends no more Odometry (which cwa must find
stale, and stop).

Usage: python3 cyclone_robot.py SECONDS ODOM_STOP_S
"""

import json
import math
import sys
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from ros_msgs import Time_, Header_, Vector3_, Point_, Quaternion_, Pose_, PoseWithCovariance_, Twist_, TwistWithCovariance_, Odometry_, Joy_


def stamp():
    t = time.time()
    return Time_(sec=int(t), nanosec=int((t % 1) * 1e9))


def main():
    seconds = float(sys.argv[1])
    odom_stop = float(sys.argv[2])
    zero_after_stop = None
    bad_sent = False
    dp = DomainParticipant(0)
    cmd_reader = DataReader(dp, Topic(dp, "rt/cmd_vel", Twist_))
    odom_writer = DataWriter(dp, Topic(dp, "rt/odom", Odometry_))
    joy_writer = DataWriter(dp, Topic(dp, "rt/joy", Joy_))
    x = y = th = 0.0
    v = w = 0.0
    received = 0
    max_v = 0.0
    dt = 0.02
    start = time.monotonic()
    k = 0
    while time.monotonic() - start < seconds:
        for s in cmd_reader.take(N=100):
            if isinstance(s, Twist_):
                received += 1
                v, w = s.linear.x, s.angular.z
                max_v = max(max_v, v)
                if zero_after_stop is None and v == 0.0 and time.monotonic() - start > odom_stop:
                    zero_after_stop = time.monotonic() - start - odom_stop
        x += v * dt * math.cos(th + 0.5 * w * dt)
        y += v * dt * math.sin(th + 0.5 * w * dt)
        th += w * dt
        zero = [0.0] * 36
        t = time.monotonic() - start
        bad = t > 3.0 and not bad_sent
        if t < odom_stop:
            odom_writer.write(
                Odometry_(
                    header=Header_(stamp=stamp(), frame_id="odom"),
                    child_frame_id="base_link",
                    pose=PoseWithCovariance_(
                        pose=Pose_(
                            position=Point_(x=math.nan if bad else x, y=y, z=0.0),
                            orientation=Quaternion_(x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2)),
                        ),
                        covariance=zero,
                    ),
                    twist=TwistWithCovariance_(
                        twist=Twist_(linear=Vector3_(x=v, y=0.0, z=0.0), angular=Vector3_(x=0.0, y=0.0, z=w)),
                        covariance=zero,
                    ),
                )
            )
        pushing = t > 1.0
        joy_writer.write(
            Joy_(
                header=Header_(stamp=stamp(), frame_id="joy"),
                axes=[math.nan if bad else 0.0, 0.5 if pushing else 0.0],
                buttons=[1 if pushing else 0],
            )
        )
        bad_sent = bad_sent or bad
        k += 1
        time.sleep(max(0.0, start + k * dt - time.monotonic()))
    print(json.dumps({"cmd_vel": received, "max_v": max_v, "x": x, "y": y, "last_v": v,
                      "zero_after_stop_s": zero_after_stop}))


if __name__ == "__main__":
    main()
