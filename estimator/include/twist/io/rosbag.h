// ROS 1 bags <-> twist sequence folders (DESIGN section 4), through Debian's rosbag_storage
// (librosbag-storage-dev) and the standard message types. Built only when rosbag_storage is
// found (CMake option TWIST_BUILD_ROSBAG; the library twist_rosbag, TWIST_HAVE_ROSBAG defined).
// twist's public headers never include ROS headers: this one does not either.
//
// What maps to what (frames and units of DESIGN section 1; times: int64 ns <-> ROS sec + nsec):
//
//   sequence                      bag (default topic)                   message
//   sequence.yaml (the text)      /twist/sequence_yaml                  std_msgs/String, latched
//   camera: K, D, size            /cam0/camera_info                     sensor_msgs/CameraInfo, frame cam0
//   every T_B_S                   /tf_static                            tf2_msgs/TFMessage: body -> cam0,
//                                                                       body -> <radar name>, body -> imu
//   events.h5                     /cam0/events                          dvs_msgs/EventArray (prophesee_
//                                                                       event_msgs/EventArray on input)
//   radar.csv, radar i            /radar<i>/points                      sensor_msgs/PointCloud2, frame <name>
//   imu.csv (IMU in B)            /imu                                  sensor_msgs/Imu, frame body
//   groundtruth.csv               /groundtruth/odometry                 nav_msgs/Odometry: frame world,
//                                                                       child body
//   (input only)                  /groundtruth/pose, /groundtruth/twist geometry_msgs/PoseStamped,
//                                                                       geometry_msgs/TwistStamped
//
// - Camera C is OpenCV's (x right, y down, z forward), as ROS's optical frames; pixel (0, 0) is
//   the centre of the top-left pixel in both. CameraInfo: K = [fx 0 cx; 0 fy cy; 0 0 1],
//   distortion_model plumb_bob (radtan, D = k1 k2 p1 p2 k3) or equidistant (D = k1 k2 k3 k4).
// - A TransformStamped from parent P to child X is T_P_X (p_P = R t p_X + t): with P = body it
//   is sequence.yaml's T_B_S of sensor X. On input any chain of static transforms is followed.
// - Events: polarity true = ON = +1 (brighter), false = -1. An EventArray holds the events of at
//   most 1 ms and at most 50000 events; its header.stamp is its FIRST event's time.
// - Radar: one PointCloud2 per scan (header.stamp = the scan's t_ns, header.seq = the scan's row
//   order in radar.csv, which orders scans of equal time), points in the radar frame S (x
//   forward, y left, z up), fields x, y, z, doppler (range rate, m/s, positive receding), snr_db
//   as FLOAT64, so that the round trip is exact (FLOAT32 on request, as RViz wants: not exact).
//   On input x, y, z and a Doppler field of any numeric type; Doppler named doppler,
//   v_doppler_mps, radial_velocity, velocity or vr (or `doppler_field`), SNR snr_db, snr or rcs
//   (or `snr_field`; none: NaN).
// - Imu: angular_velocity (rad/s) and linear_acceleration (specific force, m/s^2) in B
//   (frame_id body); orientation_covariance[0] = -1 (no orientation, REP 145). On input a frame
//   other than body is rotated into B with tf_static (the lever arm's terms are neglected).
// - Odometry (REP 105): pose = T_W_B in frame world; twist in child_frame_id = body: v_B, w_B,
//   exactly DESIGN's twist. TwistStamped on input: in its header.frame_id, body or the pose's
//   world frame (then rotated into B); it is paired with the PoseStamped of the same stamp.
//   PoseStamped alone (motion capture): v_B, w_B by central differences of the poses.
// - Stamps are the truth; a bag's record times are the stamps (at least 1 ns: rosbag refuses 0).
//   A negative time cannot be a ROS time (unsigned seconds): writing it is an error.
// - A bag with /twist/sequence_yaml gets its sequence.yaml back verbatim (noise, radar field of
//   view, time offsets, what no standard message holds) and its times unchanged; any other bag
//   is calibrated from camera_info and tf_static, and its times start at 0 (the earliest stamp
//   read is subtracted; the summary says how much).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "twist/io/options_fwd.h"
#include "twist/types.h"

namespace twist::io {

// Topic per stream, field and frame names: the YAML map of `twist-convert --topics FILE`.
struct BagTopics {
  std::string sequence_yaml = "/twist/sequence_yaml";  // sequence.yaml's text (std_msgs/String)
  std::string events = "/cam0/events";                 // dvs_msgs/EventArray (or prophesee's)
  std::string camera_info = "/cam0/camera_info";       // sensor_msgs/CameraInfo
  std::vector<std::string> radars;                     // PointCloud2 per radar; empty: /radar<i>/points
  std::string imu = "/imu";                            // sensor_msgs/Imu
  std::string odometry = "/groundtruth/odometry";      // nav_msgs/Odometry
  std::string pose = "/groundtruth/pose";              // geometry_msgs/PoseStamped (input)
  std::string twist = "/groundtruth/twist";            // geometry_msgs/TwistStamped (input)
  std::string tf_static = "/tf_static";                // tf2_msgs/TFMessage
  std::string doppler_field;                           // PointCloud2 Doppler field; empty: the known names
  std::string snr_field;                               // PointCloud2 SNR field; empty: snr_db, snr, rcs
  std::string body_frame = "body";                     // tf frame of B
  std::string world_frame = "world";                   // tf frame of W (written)
  std::string camera_frame = "cam0";                   // tf frame of the camera (written)
  std::vector<std::string> given;                      // keys the YAML map set (their topics must exist)
};
const Fields<BagTopics>& bag_topics_fields();
// The defaults with FILE's keys over them; a bad key is "FILE:line: key: problem".
BagTopics read_bag_topics(const std::filesystem::path& file);

struct BagWriteOptions {
  std::size_t max_events_per_message = 50000;  // an EventArray holds at most this many events
  TimeNs max_message_span_ns = 1000000;        // ... and events of at most this time span (1 ms)
  bool radar_float32 = false;                  // PointCloud2 fields as FLOAT32 (RViz), not exact
};

// What a conversion wrote, for the tool's summary.
struct BagSummary {
  std::uint64_t events = 0;
  std::uint64_t event_messages = 0;
  std::uint64_t scans = 0;
  std::uint64_t detections = 0;
  std::uint64_t imu = 0;
  std::uint64_t groundtruth = 0;
  std::size_t radars = 0;
  bool camera = false;
  bool sequence_yaml = false;  // read: the bag held sequence.yaml; write: it was written
  TimeNs time_origin_ns = 0;   // read: subtracted from every stamp (0 for twist's own bags)
  std::vector<std::string> notes;  // what was assumed (e.g. the Doppler field used per radar)
};

bool is_bag_path(const std::filesystem::path& p);  // by extension: .bag

// Sequence folder -> bag. The bag is written as BAG.partial and renamed when whole. Throws
// InputError for a bad sequence or a time rosbag cannot hold.
BagSummary write_sequence_to_bag(const std::filesystem::path& seq_dir, const std::filesystem::path& bag,
                                 const BagTopics& topics = {}, const BagWriteOptions& opt = {});

// Bag -> the files of a sequence folder in out_dir (which must exist and be empty; the caller
// renames it when whole). Throws InputError naming the bag, the topic and message index, and
// the problem: a missing topic (and the topics the bag has), a wrong type, an unknown Doppler
// field (and the fields the cloud has), a missing transform, a truncated or unreadable file.
BagSummary read_bag_to_sequence(const std::filesystem::path& bag, const std::filesystem::path& out_dir,
                                const BagTopics& topics = {});

}  // namespace twist::io
