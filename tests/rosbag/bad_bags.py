"""Bad bags: twist-convert exits 1 with `twist-convert: error: BAG:...: problem` naming what is
wrong, never a crash or a half-written sequence: a missing topic (named, with the topics the bag
has), an unknown Doppler field (with the fields the cloud has), a truncated file at several
lengths, a file that is no bag, a message of the wrong type, a bad key in the --topics map, a
missing transform, events going back in time.

usage: bad_bags.py TWIST_CONVERT WORK_DIR [sanitized]

With `sanitized` (an ASan build of twist-convert) the damaged bags on which rosbag_storage itself
overflows its buffers are left out: ASan reports the overflow in Debian's library, and the crash
guard that refuses such files is off under ASan (so that a crash of twist's own code shows).
"""
import os
import shutil
import subprocess
import sys

import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from sensor_msgs import point_cloud2
from sensor_msgs.msg import CameraInfo, Imu, PointField
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

import msgdefs

convert, work = sys.argv[1], sys.argv[2]
sanitized = len(sys.argv) > 3 and sys.argv[3] == "sanitized"
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
failures = []
n_out = 0


def expect_error(what, bag, needles, topics=None, partial_ok=False):
    """twist-convert BAG -> a new folder: exit 1, every needle in the message, no folder left
    (but OUT.partial where the process ended from the crash guard, as io/events.cpp's does)."""
    global n_out
    n_out += 1
    out = f"{work}/out{n_out}"
    cmd = [convert, "--from", bag, "--to", out]
    if topics is not None:
        with open(f"{work}/topics{n_out}.yaml", "w") as f:
            f.write(topics)
        cmd += ["--topics", f"{work}/topics{n_out}.yaml"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    err = r.stderr.strip()
    ok = r.returncode == 1 and err.startswith("twist-convert: error: ") and all(n in err for n in needles)
    left = os.path.exists(out) or (os.path.exists(out + ".partial") and not partial_ok)
    print(("ok  " if ok and not left else "FAIL") + f" {what}: exit {r.returncode}: {err}")
    if not ok:
        failures.append(f"{what}: expected exit 1 naming {needles}")
    if left:
        failures.append(f"{what}: a refused conversion left a folder")


def cloud(fields, pts, t):
    h = Header(stamp=t, frame_id="body")  # the radar is B (no tf_static needed)
    return point_cloud2.create_cloud(h, [PointField(n, 4 * i, PointField.FLOAT32, 1) for i, n in enumerate(fields)], pts)


def good_bag(path, doppler="doppler", n_scans=50):
    """A small bag of radar scans and an IMU in ESIM-style default topics."""
    with rosbag.Bag(path, "w") as bag:
        for k in range(n_scans):
            t = rospy.Time(100, k * 10000000)
            bag.write("/radar0/points", cloud(["x", "y", "z", doppler], [(1.0 + k, 2.0, 0.5, -0.3)] * 30, t), t)
            m = Imu()
            m.header.stamp, m.header.frame_id = t, "body"
            bag.write("/imu", m, t)


base = f"{work}/good.bag"
good_bag(base)
r = subprocess.run([convert, "--from", base, "--to", f"{work}/good"], capture_output=True, text=True)
if r.returncode != 0:
    failures.append(f"the good bag is refused: {r.stderr}")
print(r.stdout.strip())

# A missing topic: the map names one the bag lacks
expect_error("missing topic", base, ["/ars548/detections", "no such topic", "the bag has: /imu (sensor_msgs/Imu), /radar0/points (sensor_msgs/PointCloud2)"],
             topics="radars: [/ars548/detections]\n")
# An unknown Doppler field: none of the known names, or not the one the map gives
unk = f"{work}/unknown_field.bag"
good_bag(unk, doppler="range_rate_xyz")
expect_error("unknown Doppler field", unk, ["/radar0/points: message 0", "no Doppler field", "the cloud has: x, y, z, range_rate_xyz"])
expect_error("mapped Doppler field absent", base, ["no Doppler field 'vel'", "the cloud has: x, y, z, doppler"],
             topics="doppler_field: vel\n")

# Truncated files: cut at several lengths (the index at the end goes first)
data = open(base, "rb").read()
for frac in (0.99, 0.75, 0.5, 0.1):
    cut = f"{work}/cut{int(frac * 100)}.bag"
    with open(cut, "wb") as f:
        f.write(data[:int(len(data) * frac)])
    expect_error(f"truncated to {int(frac * 100)}%", cut, [cut + ":"])
cut = f"{work}/tiny.bag"
with open(cut, "wb") as f:
    f.write(data[:20])
expect_error("truncated in the header", cut, [cut + ":", "not a readable ROS bag"])
with open(f"{work}/text.bag", "w") as f:
    f.write("not a bag\n")
expect_error("not a bag", f"{work}/text.bag", ["text.bag:", "not a readable ROS bag"])
expect_error("no such file", f"{work}/absent.bag", ["absent.bag: no such file"])

# A wrong type on a topic
wrong = f"{work}/wrong_type.bag"
with rosbag.Bag(wrong, "w") as bag:
    t = rospy.Time(5, 0)
    m = Imu()
    m.header.stamp = t
    bag.write("/radar0/points", m, t)
expect_error("wrong type", wrong, ["/radar0/points", "type sensor_msgs/Imu, expected sensor_msgs/PointCloud2"])

# A bad key in the map: file and line
expect_error("bad map key", base, ["topics", ".yaml:2: radar: unknown key"], topics="imu: /imu\nradar: [/x]\n")

# Events: no camera_info; a missing transform; time going back
ev_cls, e_cls = msgdefs.message_class("dvs_msgs")


def events_bag(path, with_info, frame, times):
    with rosbag.Bag(path, "w") as bag:
        t0 = rospy.Time(10, 0)
        if with_info:
            ci = CameraInfo(width=100, height=80, K=[100, 0, 50, 0, 100, 40, 0, 0, 1])
            ci.header.frame_id, ci.header.stamp = frame, t0
            bag.write("/cam0/camera_info", ci, t0)
            tf = TransformStamped()
            tf.header.frame_id, tf.child_frame_id = "body", "cam0"
            tf.transform.rotation.w = 1.0
            bag.write("/tf_static", TFMessage(transforms=[tf]), t0)
        for k, ts in enumerate(times):
            msg = ev_cls()
            msg.width, msg.height = 100, 80
            msg.events = [e_cls(x=1, y=2, ts=rospy.Time(10, t), polarity=True) for t in ts]
            msg.header.stamp = msg.events[0].ts
            bag.write("/cam0/events", msg, msg.header.stamp)


events_bag(f"{work}/no_info.bag", False, "cam0", [[1, 2], [3, 4]])
expect_error("events without camera_info", f"{work}/no_info.bag",
             ["/cam0/camera_info: no such topic", "the events need the camera's size and intrinsics"])
events_bag(f"{work}/no_tf.bag", True, "dvs_optical", [[1, 2], [3, 4]])
expect_error("missing transform", f"{work}/no_tf.bag", ["no transform from the body frame 'body' to 'dvs_optical'", "body -> cam0"])
events_bag(f"{work}/back_in_time.bag", True, "cam0", [[1, 5], [3, 4]])
expect_error("events back in time", f"{work}/back_in_time.bag", ["/cam0/events: message 1", "event 0", "time order"])

# Damaged bags on which rosbag_storage itself crashes (found by the mutations below): refused
here = os.path.dirname(os.path.abspath(__file__))
for name in [] if sanitized else sorted(os.listdir(f"{here}/crashers")):
    expect_error(f"crasher {name}", f"{here}/crashers/{name}", [name, "rosbag_storage crashed reading this file"],
                 partial_ok=True)

# Mutated copies of the good bag: exit 0 or 1, never a signal
import random
rng = random.Random(2)
codes = {}
if sanitized:
    print("sanitized build: the crashers and mutated bags are left out (ASan reports rosbag_storage's own overflows)")
for i in range(0 if sanitized else 60):
    d = bytearray(data)
    for _ in range(rng.choice([1, 2, 4, 8, 16])):
        d[rng.randrange(len(d))] = rng.randrange(256)
    with open(f"{work}/mutated.bag", "wb") as f:
        f.write(d)
    shutil.rmtree(f"{work}/mut", ignore_errors=True)
    shutil.rmtree(f"{work}/mut.partial", ignore_errors=True)
    r = subprocess.run([convert, "--from", f"{work}/mutated.bag", "--to", f"{work}/mut"], capture_output=True, timeout=60)
    codes[r.returncode] = codes.get(r.returncode, 0) + 1
    if r.returncode not in (0, 1):
        shutil.copy(f"{work}/mutated.bag", f"{work}/crash{i}.bag")
        failures.append(f"mutated bag {i}: exit {r.returncode} (kept as {work}/crash{i}.bag)")
print("mutated bags, exit codes:", codes)

if failures:
    print("\n".join(failures))
    sys.exit(f"{len(failures)} checks failed")
shutil.rmtree(work)
print("ok")
