"""Reads a recording of `rhythm demo` with the official `mcap` reader, independently of rhythm.

Checks that every message decodes as JSON and validates against its channel's JSON Schema, that
the DOF names, the JointState-shaped joint states (with names and efforts), the transforms and
the URDF (attachment and /robot_description) are there, that the chunks are zstd-compressed, and
that the measured hand composed from /tf lies within the arm's reach. Exit status 0: all held.
Usage: python check_mcap.py FILE.mcap DOF_NAME...
"""

import json
import math
import sys
import xml.etree.ElementTree as ET

import jsonschema
from mcap.reader import make_reader

JOINTS = [
    f"{arm}_{j}"
    for arm in ("right", "left")
    for j in ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow")
]


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def rotate(q, v):
    x, y, z, _ = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return (x, y, z)


def compose(transforms, frame):
    """The origin and orientation of `frame` in the root frame, by walking parents."""
    if frame not in transforms:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
    t = transforms[frame]
    p, q = compose(transforms, t["parent_frame_id"])
    tr = t["translation"]
    off = rotate(q, (tr["x"], tr["y"], tr["z"]))
    r = t["rotation"]
    return (p[0] + off[0], p[1] + off[1], p[2] + off[2]), qmul(q, (r["x"], r["y"], r["z"], r["w"]))


def main():
    path, dofs = sys.argv[1], sys.argv[2:]
    counts = {}
    validators = {}
    urdf_topic = None
    tf_frames = set()
    efforts = 0
    reach_checked = 0
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        compressions = {c.compression for c in summary.chunk_indexes}
        assert compressions == {"zstd"}, f"chunks compressed as {compressions}"
        attachments = list(reader.iter_attachments())
        assert [a.name for a in attachments] == ["hoap2.urdf"], attachments
        urdf = attachments[0].data.decode()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        assert metadata["rhythm"]["dof_names"].split(",") == dofs, metadata
        assert metadata["rhythm"]["joint_names"].split(",") == JOINTS, metadata
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            if channel.topic not in validators:
                validators[channel.topic] = jsonschema.Draft202012Validator(json.loads(schema.data))
            value = json.loads(message.data)
            validators[channel.topic].validate(value)
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/rhythm/learner":
                assert value["dof"] == dofs, value["dof"]
            elif channel.topic in ("/rhythm/joint_states", "/rhythm/joint_commands"):
                assert "JointState" in schema.name
                assert value["name"] == JOINTS
                n = len(value["position"])
                assert n in (0, 8) and len(value["velocity"]) == n
                if channel.topic == "/rhythm/joint_states" and n:
                    assert len(value["effort"]) == 8
                    efforts += any(abs(e) > 1e-6 for e in value["effort"])
            elif channel.topic == "/tf":
                assert schema.name == "foxglove.FrameTransforms"
                ts = {t["child_frame_id"]: t for t in value["transforms"]}
                tf_frames |= set(ts)
                for arm in ("right", "left"):
                    hand, _ = compose(ts, f"{arm}_hand")
                    shoulder, _ = compose(ts, f"{arm}_shoulder_pitch_link")
                    d = math.dist(hand, shoulder)
                    assert 0.0 < d <= 0.201 + 1e-9, f"{arm} hand {d} m from its shoulder"
                    reach_checked += 1
            elif channel.topic == "/robot_description":
                urdf_topic = value["data"]
            elif channel.topic == "/rhythm/target_hands":
                assert schema.name == "foxglove.SceneUpdate"
    assert urdf_topic == urdf, "the /robot_description message is the attached URDF"
    robot = ET.fromstring(urdf)
    joints = [j.get("name") for j in robot.iter("joint") if j.get("type") == "revolute"]
    assert joints == JOINTS, joints
    links = {l.get("name") for l in robot.iter("link")}
    assert tf_frames <= links, f"frames outside the URDF: {tf_frames - links}"
    assert tf_frames == links - {"torso"}, f"links without a transform: {links - tf_frames}"
    for topic in ("/rhythm/learner", "/rhythm/joint_states", "/rhythm/joint_commands", "/tf"):
        assert counts.get(topic, 0) > 100, f"{topic}: {counts.get(topic, 0)} messages"
    assert efforts > 0, "no joint state carried a torque"
    total = sum(counts.values())
    print(f"{path}: {total} messages on {len(counts)} channels decoded and valid; "
          f"{reach_checked} hand positions checked; URDF with {len(joints)} joints")


if __name__ == "__main__":
    main()
