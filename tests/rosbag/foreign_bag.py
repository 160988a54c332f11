"""A bag in another tool's conventions, written with Debian's python3-rosbag, read by
twist-convert with a --topics map: its events, detections (in the radar frame), IMU samples (rotated
into the body frame), ground truth and calibration (camera_info, a chain of tf_static transforms)
come back with the values written.

  1. dvs_msgs/EventArray (genpy classes built from the definition), a radar PointCloud2 of
     float32 x, y, z, v_doppler_mps (found by its name) and rcs, nav_msgs/Odometry, Imu in its
     own frame, topics of a rpg_dvs_ros + ti_mmwave + vicon setup, body frame base_link.
  2. prophesee_event_msgs/EventArray, a Doppler field of a name of its own (doppler_field),
     PoseStamped + TwistStamped (the twist in the world frame).

usage: foreign_bag.py TWIST_CONVERT WORK_DIR
"""
import csv
import math
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np
import rosbag
import rospy
import yaml
from geometry_msgs.msg import PoseStamped, TransformStamped, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs import point_cloud2
from sensor_msgs.msg import CameraInfo, Imu, PointField
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

import msgdefs

convert, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
failures = []
T0 = 1700000000  # Unix seconds: a real recording's clock


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def stamp(ns):
    return rospy.Time(secs=ns // 1000000000, nsecs=ns % 1000000000)


def quat_z(angle):  # rotation about z, as [x, y, z, w]
    return [0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)]


def rot(q):  # 3x3 from [x, y, z, w]
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]


def tf(parent, child, t, q):
    m = TransformStamped()
    m.header.frame_id, m.child_frame_id = parent, child
    m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = t
    m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z, m.transform.rotation.w = q
    return m


def table(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


rng = np.random.default_rng(7)
W, H = 240, 180
# The camera: optical frame 'dvs' under base_link (x right, y down, z forward = body x).
q_cam = [-0.5, 0.5, -0.5, 0.5]
t_cam = [0.1, 0.02, -0.03]
# The radar: base_link -> radar_mount (yawed 30 deg, forward 0.2 m) -> ti_radar (up 0.05 m): a chain.
q_mount, t_mount = quat_z(math.radians(30)), [0.2, 0.0, 0.0]
t_radar = [0.0, 0.0, 0.05]
q_imu = quat_z(math.pi / 2)  # the IMU's frame turned 90 deg about z


def write_bag(path, prophesee, pose_twist, doppler_name):
    ev_cls, e_cls = msgdefs.message_class("prophesee_event_msgs" if prophesee else "dvs_msgs")
    events = []  # (t_ns, x, y, p)
    with rosbag.Bag(path, "w") as bag:
        t_first = T0 * 10**9 + 500000000  # the earliest stamp of the bag (an IMU sample)
        tfm = TFMessage(transforms=[tf("base_link", "dvs", t_cam, q_cam),
                                    tf("base_link", "radar_mount", t_mount, q_mount),
                                    tf("radar_mount", "ti_radar", t_radar, [0, 0, 0, 1]),
                                    tf("base_link", "imu_link", [0, 0, 0], q_imu)])
        bag.write("/tf_static", tfm, stamp(t_first))
        ci = CameraInfo()
        ci.header.frame_id, ci.header.stamp = "dvs", stamp(t_first)
        ci.width, ci.height = W, H
        ci.distortion_model = "plumb_bob"
        ci.D = [-0.1, 0.02, 0.001, -0.002, 0.0]
        ci.K = [200.5, 0, 119.25, 0, 201.5, 90.75, 0, 0, 1]
        bag.write("/dvs/camera_info", ci, stamp(t_first))
        # events: 5 messages of 300 events, 2 ms apart
        t = t_first + 1000
        for k in range(5):
            msg = ev_cls()
            msg.header.frame_id = "dvs"
            msg.width, msg.height = W, H
            for _ in range(300):
                t += int(rng.integers(0, 5000))
                e = e_cls(x=int(rng.integers(0, W)), y=int(rng.integers(0, H)), ts=stamp(t),
                          polarity=bool(rng.integers(0, 2)))
                msg.events.append(e)
                events.append((t, e.x, e.y, 1 if e.polarity else 0))
            msg.header.stamp = msg.events[-1].ts  # stamped at the last event (this driver's way)
            bag.write("/dvs/events", msg, msg.header.stamp)
        # radar scans: float32 x, y, z, the Doppler, rcs
        fields = [PointField("x", 0, PointField.FLOAT32, 1), PointField("y", 4, PointField.FLOAT32, 1),
                  PointField("z", 8, PointField.FLOAT32, 1), PointField(doppler_name, 12, PointField.FLOAT32, 1),
                  PointField("rcs", 16, PointField.FLOAT32, 1)]
        scans = []
        for k in range(4):
            ts = t_first + 2000000 + k * 50000000
            pts = [(float(rng.uniform(1, 20)), float(rng.uniform(-5, 5)), float(rng.uniform(-1, 1)),
                    float(rng.uniform(-3, 3)), float(rng.uniform(0, 30))) for _ in range(20 + k)]
            h = Header(stamp=stamp(ts), frame_id="ti_radar")
            bag.write("/ti_mmwave/radar_scan_pcl", point_cloud2.create_cloud(h, fields, pts), stamp(ts))
            scans.append((ts, np.array(pts, dtype=np.float32).astype(np.float64)))
        # IMU in imu_link, 10 samples
        imu = []
        for k in range(10):
            m = Imu()
            ts = t_first + k * 5000000
            m.header.stamp, m.header.frame_id = stamp(ts), "imu_link"
            g, a = rng.normal(size=3), rng.normal(size=3) + [0, 0, 9.81]
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = g
            m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = a
            bag.write("/imu/data", m, stamp(ts))
            imu.append((ts, g, a))
        # ground truth, 6 samples: Odometry of base_link, or PoseStamped + TwistStamped in world
        gt = []
        for k in range(6):
            ts = t_first + 3000000 + k * 20000000
            p = rng.normal(size=3)
            q = quat_z(0.1 * k)
            v, w = rng.normal(size=3), rng.normal(size=3)
            gt.append((ts, p, q, v, w))
            if pose_twist:
                ps = PoseStamped()
                ps.header.stamp, ps.header.frame_id = stamp(ts), "map"
                ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = p
                ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z, ps.pose.orientation.w = q
                bag.write("/mocap/pose", ps, stamp(ts))
                tw = TwistStamped()
                tw.header.stamp, tw.header.frame_id = stamp(ts), "map"  # in W
                vw, ww = rot(q) @ v, rot(q) @ w
                tw.twist.linear.x, tw.twist.linear.y, tw.twist.linear.z = vw
                tw.twist.angular.x, tw.twist.angular.y, tw.twist.angular.z = ww
                bag.write("/mocap/twist", tw, stamp(ts))
            else:
                o = Odometry()
                o.header.stamp, o.header.frame_id, o.child_frame_id = stamp(ts), "odom", "base_link"
                o.pose.pose.position.x, o.pose.pose.position.y, o.pose.pose.position.z = p
                (o.pose.pose.orientation.x, o.pose.pose.orientation.y, o.pose.pose.orientation.z,
                 o.pose.pose.orientation.w) = q
                o.twist.twist.linear.x, o.twist.twist.linear.y, o.twist.twist.linear.z = v
                o.twist.twist.angular.x, o.twist.twist.angular.y, o.twist.twist.angular.z = w
                bag.write("/vicon/odom", o, stamp(ts))
    return t_first, events, scans, imu, gt


def run_case(name, prophesee, pose_twist, doppler_name, topics):
    bag = f"{work}/{name}.bag"
    t_first, events, scans, imu, gt = write_bag(bag, prophesee, pose_twist, doppler_name)
    with open(f"{work}/{name}.yaml", "w") as f:
        f.write(topics)
    out = f"{work}/{name}"
    r = subprocess.run([convert, "--from", bag, "--to", out, "--topics", f"{work}/{name}.yaml"],
                       capture_output=True, text=True)
    print(r.stdout, r.stderr)
    check(r.returncode == 0, f"{name}: twist-convert exit {r.returncode}")
    if r.returncode != 0:
        return
    check(f"times from {t_first} ns" in r.stdout, f"{name}: the summary names the time origin")
    info = yaml.safe_load(open(f"{out}/sequence.yaml"))
    cam = info["camera"]
    check((cam["width"], cam["height"], cam["fx"], cam["fy"], cam["cx"], cam["cy"]) == (W, H, 200.5, 201.5, 119.25, 90.75),
          f"{name}: camera intrinsics from camera_info: {cam}")
    check(cam["distortion"] == {"model": "radtan", "coeffs": [-0.1, 0.02, 0.001, -0.002, 0.0]}, f"{name}: distortion")
    check(np.allclose(cam["T_B_S"]["q_xyzw"], q_cam, atol=1e-12) and np.allclose(cam["T_B_S"]["t"], t_cam, atol=1e-12),
          f"{name}: camera T_B_S from tf_static")
    r0 = info["radars"][0]
    t_expect = np.array(t_mount) + rot(q_mount) @ np.array(t_radar)
    check(r0["name"] == "ti_radar" and r0["dims"] == 3, f"{name}: radar name / dims {r0}")
    check(np.allclose(r0["T_B_S"]["q_xyzw"], q_mount, atol=1e-12) and np.allclose(r0["T_B_S"]["t"], t_expect, atol=1e-12),
          f"{name}: radar T_B_S through the tf chain: {r0['T_B_S']}")
    check("doppler" not in r0.get("noise", {}), f"{name}: the Doppler noise stays unstated")
    check(info["duration_ns"] > 0, f"{name}: duration")
    # events: every one, times from the origin
    with h5py.File(f"{out}/events.h5", "r") as f:
        got = np.stack([f["events"][k][:].astype(np.int64) for k in ("t", "x", "y", "p")], axis=1)
    want = np.array(events, dtype=np.int64)
    want[:, 0] -= t_first
    check(got.shape == want.shape and np.array_equal(got, want), f"{name}: {len(got)} events read, {len(want)} written")
    # detections: in the radar frame, float32 values exactly
    _, radar = table(f"{out}/radar.csv")
    want = np.concatenate([np.column_stack([np.full(len(p), ts - t_first), np.zeros(len(p)), p]) for ts, p in scans])
    check(radar.shape == want.shape and np.array_equal(radar, want), f"{name}: detections (t, radar, x, y, z, doppler, rcs)")
    # IMU: into the body frame
    _, got = table(f"{out}/imu.csv")
    R = rot(q_imu)
    want = np.array([[ts - t_first, *(R @ g), *(R @ a)] for ts, g, a in imu])
    check(got.shape == want.shape and np.allclose(got, want, rtol=0, atol=1e-12), f"{name}: IMU rotated into base_link")
    # ground truth: T_W_B, v_B, w_B
    _, got = table(f"{out}/groundtruth.csv")
    want = np.array([[ts - t_first, *p, *q, *v, *w] for ts, p, q, v, w in gt])
    check(got.shape == want.shape and np.allclose(got, want, rtol=0, atol=1e-12), f"{name}: ground truth")


run_case("dvs_odometry", False, False, "v_doppler_mps",
         "events: /dvs/events\ncamera_info: /dvs/camera_info\nradars: [/ti_mmwave/radar_scan_pcl]\n"
         "imu: /imu/data\nodometry: /vicon/odom\nbody_frame: base_link\n")
run_case("prophesee_pose", True, True, "radial_speed",
         "events: /dvs/events\ncamera_info: /dvs/camera_info\nradars: [/ti_mmwave/radar_scan_pcl]\n"
         "imu: /imu/data\npose: /mocap/pose\ntwist: /mocap/twist\n"
         "body_frame: base_link\ndoppler_field: radial_speed\nsnr_field: rcs\n")


def poses_only():
    """PoseStamped alone (motion capture): v_B, w_B by central differences, exact for a constant
    body rate about z and a constant world velocity."""
    bag_path, out = f"{work}/poses.bag", f"{work}/poses"
    w, vW = 0.5, np.array([1.0, 2.0, 0.0])
    with rosbag.Bag(bag_path, "w") as bag:
        for k in range(11):
            t = 0.01 * k
            ps = PoseStamped()
            ps.header.stamp, ps.header.frame_id = stamp(T0 * 10**9 + 10000000 * k), "world"
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = vW * t
            ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z, ps.pose.orientation.w = quat_z(w * t)
            bag.write("/optitrack/davis", ps, ps.header.stamp)
            m = Imu()
            m.header.stamp, m.header.frame_id = ps.header.stamp, "body"
            bag.write("/imu", m, ps.header.stamp)
    with open(f"{work}/poses.yaml", "w") as f:
        f.write("pose: /optitrack/davis\n")
    r = subprocess.run([convert, "--from", bag_path, "--to", out, "--topics", f"{work}/poses.yaml"], capture_output=True, text=True)
    print(r.stdout, r.stderr)
    check(r.returncode == 0 and "central differences" in r.stdout, f"poses only: exit {r.returncode}")
    if r.returncode != 0:
        return
    _, got = table(f"{out}/groundtruth.csv")
    vB = np.array([rot(quat_z(w * 0.01 * k)).T @ vW for k in range(11)])
    check(got.shape == (11, 14), "poses only: 11 samples")
    check(np.allclose(got[:, 8:11], vB, atol=1e-9) and np.allclose(got[:, 11:14], [0, 0, w], atol=1e-9),
          "poses only: v_B, w_B by central differences")


poses_only()

if failures:
    sys.exit(f"{len(failures)} checks failed")
shutil.rmtree(work)
print("ok")
