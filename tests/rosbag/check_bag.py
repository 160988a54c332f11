"""A bag twist-convert wrote from a sequence, read with ROS's own Python (Debian's python3-rosbag,
genpy), checked against the sequence's files: the standard types and their MD5 sums, every event
and every detection with the same values, the IMU and ground-truth samples, camera_info and
tf_static, sequence.yaml's text.

usage: check_bag.py SEQ BAG
"""
import csv
import sys

import h5py
import numpy as np
import rosbag
import yaml

import msgdefs

seq, bag_path = sys.argv[1], sys.argv[2]
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def table(name):
    with open(f"{seq}/{name}") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


info = yaml.safe_load(open(f"{seq}/sequence.yaml"))
bag = rosbag.Bag(bag_path)
topics = bag.get_type_and_topic_info()[1]
expected_types = {
    "/cam0/events": "dvs_msgs/EventArray",
    "/cam0/camera_info": "sensor_msgs/CameraInfo",
    "/radar0/points": "sensor_msgs/PointCloud2",
    "/imu": "sensor_msgs/Imu",
    "/groundtruth/odometry": "nav_msgs/Odometry",
    "/tf_static": "tf2_msgs/TFMessage",
    "/twist/sequence_yaml": "std_msgs/String",
}
for topic, t in expected_types.items():
    check(topic in topics and topics[topic].msg_type == t, f"{topic}: type {topics.get(topic)} expected {t}")

# Every connection's MD5 and definition are ROS's: the standard types' from their Python
# classes, dvs_msgs' from genmsg on the upstream .msg texts.
for c in bag._connections.values():
    if c.datatype == "dvs_msgs/EventArray":
        md5, text = msgdefs.genmsg_md5_and_text("dvs_msgs", "EventArray")
    else:
        pkg, name = c.datatype.split("/")
        cls = getattr(__import__(pkg + ".msg", fromlist=[name]), name)
        md5, text = cls._md5sum, cls._full_text
    check(c.md5sum == md5, f"{c.topic}: md5 {c.md5sum} != {md5}")
    if c.datatype != "dvs_msgs/EventArray":  # genpy's _full_text drops gencpp's final newline
        text, msg_def = text.rstrip("\n"), c.msg_def.rstrip("\n")
    else:
        msg_def = c.msg_def
    check(msg_def == text, f"{c.topic}: message_definition differs from ROS's")

# sequence.yaml travels verbatim
texts = [m.data for _, m, _ in bag.read_messages(topics=["/twist/sequence_yaml"])]
check(texts == [open(f"{seq}/sequence.yaml").read()], "sequence.yaml text differs")

# Events: every one, in order. The messages are deserialised by genpy (the first and last in
# full, as objects) and every event is compared through numpy on the same bytes (13 bytes each,
# the dvs_msgs/Event layout), which genpy's object per event makes too slow for millions.
with h5py.File(f"{seq}/events.h5", "r") as f:
    ev = {k: f["events"][k][:] for k in ("t", "x", "y", "p")}
ev_dtype = np.dtype([("x", "<u2"), ("y", "<u2"), ("sec", "<u4"), ("nsec", "<u4"), ("p", "u1")])
parts, stamps, nmsg = [], [], 0
cam = info["camera"]
for _, raw, _ in bag.read_messages(topics=["/cam0/events"], raw=True):
    data = raw[1]
    msg = raw[4]()
    msg.deserialize(data)
    check(msg.width == cam["width"] and msg.height == cam["height"], "EventArray width/height")
    n = len(msg.events)
    arr = np.frombuffer(data, dtype=ev_dtype, count=n, offset=len(data) - 13 * n)
    for j in (0, n - 1):  # genpy's objects agree with the numpy view of the bytes
        e = msg.events[j]
        check((e.x, e.y, e.ts.secs, e.ts.nsecs, e.polarity) ==
              (arr[j]["x"], arr[j]["y"], arr[j]["sec"], arr[j]["nsec"], bool(arr[j]["p"])), "genpy vs bytes")
    check(msg.header.stamp == msg.events[0].ts, "EventArray stamp is its first event's time")
    t = arr["sec"].astype(np.int64) * 1000000000 + arr["nsec"].astype(np.int64)
    check(t[-1] - t[0] < 1000000 and n <= 50000, "an EventArray spans < 1 ms and <= 50000 events")
    parts.append((t, arr))
    nmsg += 1
t = np.concatenate([p[0] for p in parts])
arr = np.concatenate([p[1] for p in parts])
check(len(t) == len(ev["t"]), f"{len(t)} events in the bag, {len(ev['t'])} in the sequence")
if len(t) == len(ev["t"]):
    check(np.array_equal(t, ev["t"]), "event times")
    check(np.array_equal(arr["x"], ev["x"]) and np.array_equal(arr["y"], ev["y"]), "event pixels")
    check(np.array_equal(arr["p"], ev["p"]), "event polarities (1 = ON)")
print(f"events: {len(t)} in {nmsg} messages")

# Radar: every detection, FLOAT64, in the radar frame, stamps the scans' t_ns.
hdr, radar = table("radar.csv")
rows = []
for _, m, _ in bag.read_messages(topics=["/radar0/points"]):
    names = [f.name for f in m.fields]
    check(names == ["x", "y", "z", "doppler", "snr_db"] and all(f.datatype == 8 for f in m.fields),
          f"PointCloud2 fields {names}")
    check(m.header.frame_id == info["radars"][0]["name"], "PointCloud2 frame_id is the radar's name")
    pts = np.frombuffer(bytes(m.data), dtype="<f8").reshape(-1, 5)
    tns = m.header.stamp.secs * 1000000000 + m.header.stamp.nsecs
    for p in pts:
        rows.append([tns, 0, *p])
rows = np.array(rows)
check(rows.shape == radar.shape, f"{rows.shape[0]} detections in the bag, {radar.shape[0]} in radar.csv")
if rows.shape == radar.shape:
    check(np.array_equal(rows[:, 0], radar[:, 0]), "scan times")
    same = np.array_equal(rows[:, 2:6], radar[:, 2:6]) and np.array_equal(rows[:, 6], radar[:, 6], equal_nan=True)
    check(same, "detections x, y, z, doppler, snr_db (exact)")
print(f"radar: {rows.shape[0]} detections")

# IMU and ground truth: exact (groundtruth.csv's quaternions as its reader normalises them).
hdr, imu = table("imu.csv")
got = np.array([[m.header.stamp.to_nsec(), m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z,
                 m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z]
                for _, m, _ in bag.read_messages(topics=["/imu"])])
check(got.shape == imu.shape and np.array_equal(got, imu), "IMU samples")
hdr, gt = table("groundtruth.csv")
odo = list(bag.read_messages(topics=["/groundtruth/odometry"]))
check(all(m.header.frame_id == "world" and m.child_frame_id == "body" for _, m, _ in odo), "odometry frames")
got = np.array([[m.header.stamp.to_nsec(), *(getattr(m.pose.pose.position, a) for a in "xyz"),
                 *(getattr(m.pose.pose.orientation, a) for a in "xyzw"),
                 *(getattr(m.twist.twist.linear, a) for a in "xyz"), *(getattr(m.twist.twist.angular, a) for a in "xyz")]
                for _, m, _ in odo])
check(got.shape == gt.shape, "ground-truth count")
if got.shape == gt.shape:
    check(np.array_equal(got[:, [0, 1, 2, 3, 8, 9, 10, 11, 12, 13]], gt[:, [0, 1, 2, 3, 8, 9, 10, 11, 12, 13]]),
          "ground truth position and twist (v_B, w_B in child_frame_id body)")
    check(np.abs(got[:, 4:8] - gt[:, 4:8]).max() < 1e-15, "ground truth orientation")

# Calibration: camera_info and tf_static.
ci = [m for _, m, _ in bag.read_messages(topics=["/cam0/camera_info"])][0]
check((ci.width, ci.height) == (cam["width"], cam["height"]), "camera_info size")
check(list(ci.K) == [cam["fx"], 0, cam["cx"], 0, cam["fy"], cam["cy"], 0, 0, 1], "camera_info K")
check(ci.header.frame_id == "cam0", "camera_info frame")
tf = {(t.header.frame_id, t.child_frame_id): t.transform
      for _, m, _ in bag.read_messages(topics=["/tf_static"]) for t in m.transforms}
ct = tf.get(("body", "cam0"))
check(ct is not None, "tf_static body -> cam0")
if ct is not None:
    q = [ct.rotation.x, ct.rotation.y, ct.rotation.z, ct.rotation.w]
    tt = [ct.translation.x, ct.translation.y, ct.translation.z]
    check(q == cam["T_B_S"]["q_xyzw"] and tt == cam["T_B_S"]["t"], "tf_static body -> cam0 is T_B_S")
check(("body", info["radars"][0]["name"]) in tf, "tf_static body -> radar")

if failures:
    sys.exit(f"{len(failures)} checks failed")
print("ok")
