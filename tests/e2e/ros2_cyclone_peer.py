"""A Cyclone DDS participant with the ROS 2 type names, on loopback only: it reads rt/joint_states
and publishes a figure-8 on rt/rhythm/demonstration at 100 Hz until the file `learned` appears in
the working directory (or --seconds pass), then prints one JSON line: the joint names it saw,
how many joint states it read and how many demonstrations it published.

Run by tests/e2e/ros2.rs (`cyclone_dds_on_loopback_sees_the_joints_and_teaches_a_figure8`).
"""

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass

# Cyclone reads its configuration when the first entity is created: every packet on 127.0.0.1,
# no multicast, discovery by unicast to the well-known ports of participants on 127.0.0.1.
os.environ["CYCLONEDDS_URI"] = (
    "<CycloneDDS><Domain id='any'>"
    "<General><Interfaces><NetworkInterface address='127.0.0.1' multicast='false'/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery>"
    "</Domain></CycloneDDS>"
)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64, int32, sequence, uint32  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    effort: sequence[float64]


@dataclass
class MultiArrayDimension(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    label: str
    size: uint32
    stride: uint32


@dataclass
class MultiArrayLayout(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    dim: sequence[MultiArrayDimension]
    data_offset: uint32


@dataclass
class Float64MultiArray(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):
    layout: MultiArrayLayout
    data: sequence[float64]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()

    # ROS 2's encoding (XCDR1) and its default QoS: reliable, keep last 10, volatile.
    qos = Qos(
        Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
        Policy.History.KeepLast(10),
        Policy.Durability.Volatile,
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )
    dp = DomainParticipant(args.domain)
    states = DataReader(dp, Topic(dp, "rt/joint_states", JointState, qos=qos), qos=qos)
    demo = DataWriter(
        dp, Topic(dp, "rt/rhythm/demonstration", Float64MultiArray, qos=qos), qos=qos
    )

    names, seen, published = [], 0, 0
    t0 = time.monotonic()
    next_at = t0
    while time.monotonic() - t0 < args.seconds and not os.path.exists("learned"):
        for s in states.take(N=100):
            seen += 1
            names = list(s.name)
        phi = 2.0 * math.pi * (time.monotonic() - t0)
        demo.write(
            Float64MultiArray(
                layout=MultiArrayLayout(dim=[], data_offset=0),
                data=[150.0 * math.sin(phi), 75.0 * math.sin(2.0 * phi)],
            )
        )
        published += 1
        next_at += 0.01
        time.sleep(max(0.0, next_at - time.monotonic()))
    print(json.dumps({"names": names, "joint_states": seen, "published": published}))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
