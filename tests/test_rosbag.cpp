// LIBS: twist_rosbag twist_io
// LABELS: unit
// (Label unit only: a second label on a GoogleTest file is split by gtest_discover_tests.)
// ROS 1 bags (twist/io/rosbag.h) in C++ alone: a small sequence of two radars, events, IMU and
// ground truth -> bag -> sequence gives every value back exactly (equal-time scans in their
// order), events are chunked by count and span, the topics map is read with located errors, and
// bad input is refused with the file, the place and the problem.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "test_util.h"
#include "twist/error.h"
#include "twist/io/events.h"
#include "twist/io/rosbag.h"
#include "twist/io/sequence.h"

using namespace twist;
namespace fs = std::filesystem;

namespace {

struct Small {
  SequenceInfo info;
  std::vector<Event> events;
  std::vector<RadarScan> scans;
  std::vector<ImuSample> imu;
  std::vector<GroundTruthSample> gt;
};

Small small_sequence(const fs::path& dir) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Small s;
  s.info.duration_ns = 10000000;
  CameraCalibration cam;
  cam.width = 64;
  cam.height = 48;
  cam.fx = cam.fy = 50.123456789;
  cam.cx = 31.5;
  cam.cy = 23.5;
  cam.distortion = {"radtan", {0.1, -0.01, 0.001, 0.002}};
  cam.T_B_S.q = Quat(0.5, -0.5, 0.5, -0.5);
  cam.T_B_S.t = Vec3(0.1, 0, 0.2);
  cam.time_offset_ns = -1234;  // only sequence.yaml holds it
  s.info.camera = cam;
  for (int i = 0; i < 2; ++i) {
    RadarCalibration r;
    r.name = i ? "left" : "front";
    r.T_B_S.t = Vec3(0.5 * i, 0.1, 0);
    r.noise.doppler = 0.07;
    s.info.radars.push_back(r);
  }
  TimeNs t = 0;  // t = 0 is a valid stamp (recorded at 1 ns)
  for (int i = 0; i < 230; ++i) {
    s.events.push_back({t, static_cast<std::uint16_t>(rng() % 64), static_cast<std::uint16_t>(rng() % 48),
                        static_cast<std::int8_t>(rng() % 2 ? 1 : -1)});
    t += static_cast<TimeNs>(rng() % 20000);  // equal times too
  }
  // scans: radar 1 before radar 0 at the same instant, as a file may hold them
  for (int k = 0; k < 4; ++k) {
    for (int radar : {1, 0}) {
      RadarScan sc;
      sc.t = 1000000 * k;
      sc.radar = radar;
      for (int j = 0; j < 5 + k; ++j) {
        sc.points.push_back(Vec3(5 + u(rng), u(rng), u(rng)) * 1.000000001);
        sc.doppler.push_back(u(rng) / 3);
        sc.snr_db.push_back(j == 2 ? nan() : 20 * std::abs(u(rng)));
      }
      s.scans.push_back(sc);
    }
  }
  for (int k = 0; k < 5; ++k) s.imu.push_back({1000000 * k + 7, Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), 9.8)});
  for (int k = 0; k < 5; ++k) {
    GroundTruthSample g;
    g.t = 2000000 * k;
    g.T_W_B.q = Quat(1, u(rng), u(rng), u(rng)).normalized();
    g.T_W_B.t = Vec3(u(rng), u(rng), u(rng));
    g.v_B = Vec3(u(rng), u(rng), u(rng));
    g.w_B = Vec3(u(rng), u(rng), u(rng));
    s.gt.push_back(g);
  }
  fs::create_directories(dir);
  io::write_sequence_info(dir / "sequence.yaml", s.info);
  io::write_events(dir / "events.h5", s.events);
  io::write_radar_csv(dir / "radar.csv", s.scans);
  io::write_imu_csv(dir / "imu.csv", s.imu);
  io::write_groundtruth_csv(dir / "groundtruth.csv", s.gt);
  return s;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST(Rosbag, RoundTripIsExact) {
  const fs::path dir = test::temp_dir("rosbag");
  const Small s = small_sequence(dir / "seq");
  io::BagWriteOptions opt;
  opt.max_events_per_message = 50;
  opt.max_message_span_ns = 1000000;
  const io::BagSummary w = io::write_sequence_to_bag(dir / "seq", dir / "s.bag", {}, opt);
  EXPECT_EQ(w.events, s.events.size());
  EXPECT_EQ(w.scans, s.scans.size());
  EXPECT_FALSE(fs::exists(dir / "s.bag.partial"));
  // chunks: a new message at 50 events or when an event is 1 ms after the message's first
  std::uint64_t messages = 0;
  for (std::size_t i = 0, first = 0, n = 0; i < s.events.size(); ++i) {
    if (n == 0 || n == 50 || s.events[i].t - s.events[first].t >= 1000000) {
      ++messages;
      first = i;
      n = 0;
    }
    ++n;
  }
  EXPECT_EQ(w.event_messages, messages);
  EXPECT_GT(messages, 4u);

  fs::create_directories(dir / "back");
  const io::BagSummary r = io::read_bag_to_sequence(dir / "s.bag", dir / "back");
  EXPECT_TRUE(r.sequence_yaml);
  EXPECT_EQ(r.time_origin_ns, 0);
  EXPECT_EQ(slurp(dir / "seq" / "sequence.yaml"), slurp(dir / "back" / "sequence.yaml"));
  const auto ev = io::read_all_events(dir / "back" / "events.h5");
  ASSERT_EQ(ev.size(), s.events.size());
  for (std::size_t i = 0; i < ev.size(); ++i) {
    EXPECT_EQ(ev[i].t, s.events[i].t) << i;
    EXPECT_EQ(ev[i].x, s.events[i].x) << i;
    EXPECT_EQ(ev[i].y, s.events[i].y) << i;
    EXPECT_EQ(ev[i].p, s.events[i].p) << i;
  }
  // radar.csv, IMU: the same text (every value exact, scans in the original order)
  EXPECT_EQ(slurp(dir / "seq" / "radar.csv"), slurp(dir / "back" / "radar.csv"));
  EXPECT_EQ(slurp(dir / "seq" / "imu.csv"), slurp(dir / "back" / "imu.csv"));
  const auto gt = io::read_groundtruth_csv(dir / "back" / "groundtruth.csv");
  ASSERT_EQ(gt.size(), s.gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    EXPECT_EQ(gt[i].t, s.gt[i].t);
    EXPECT_EQ(gt[i].T_W_B.t, s.gt[i].T_W_B.t);
    EXPECT_LT((gt[i].T_W_B.q.coeffs() - s.gt[i].T_W_B.q.coeffs()).norm(), 1e-15);
    EXPECT_EQ(gt[i].v_B, s.gt[i].v_B);
    EXPECT_EQ(gt[i].w_B, s.gt[i].w_B);
  }
  fs::remove_all(dir);
}

TEST(Rosbag, Float32CloudsAreTheFloatValues) {
  const fs::path dir = test::temp_dir("rosbag");
  const Small s = small_sequence(dir / "seq");
  io::BagWriteOptions opt;
  opt.radar_float32 = true;
  io::write_sequence_to_bag(dir / "seq", dir / "s.bag", {}, opt);
  fs::create_directories(dir / "back");
  io::read_bag_to_sequence(dir / "s.bag", dir / "back");
  const auto scans = io::read_radar_csv(dir / "back" / "radar.csv", s.info.radars);
  ASSERT_EQ(scans.size(), s.scans.size());
  for (std::size_t k = 0; k < scans.size(); ++k) {
    ASSERT_EQ(scans[k].size(), s.scans[k].size());
    for (std::size_t j = 0; j < scans[k].size(); ++j) {
      EXPECT_EQ(scans[k].points[j].x(), static_cast<double>(static_cast<float>(s.scans[k].points[j].x())));
      EXPECT_EQ(scans[k].doppler[j], static_cast<double>(static_cast<float>(s.scans[k].doppler[j])));
    }
  }
  fs::remove_all(dir);
}

TEST(Rosbag, CustomTopicsRoundTrip) {
  const fs::path dir = test::temp_dir("rosbag");
  small_sequence(dir / "seq");
  {
    std::ofstream f(dir / "topics.yaml");
    f << "events: /dvs/events\nradars: [/a/points, /b/points]\nimu: /imu/data\nbody_frame: base_link\n";
  }
  const io::BagTopics topics = io::read_bag_topics(dir / "topics.yaml");
  EXPECT_EQ(topics.radars, (std::vector<std::string>{"/a/points", "/b/points"}));
  io::write_sequence_to_bag(dir / "seq", dir / "s.bag", topics);
  fs::create_directories(dir / "back");
  // with the default topics the map's radar topics are missing, named with the bag's topics
  try {
    io::read_bag_to_sequence(dir / "s.bag", dir / "back");
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/radar0/points: no such topic"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("/a/points (sensor_msgs/PointCloud2)"), std::string::npos) << e.what();
  }
  fs::remove_all(dir / "back");
  fs::create_directories(dir / "back");
  io::read_bag_to_sequence(dir / "s.bag", dir / "back", topics);
  EXPECT_EQ(slurp(dir / "seq" / "radar.csv"), slurp(dir / "back" / "radar.csv"));
  EXPECT_EQ(io::read_all_events(dir / "back" / "events.h5").size(), 230u);
  fs::remove_all(dir);
}

TEST(Rosbag, TopicsMapErrorsAreLocated) {
  const fs::path dir = test::temp_dir("rosbag");
  std::ofstream(dir / "t.yaml") << "imu: /imu\nradars: /one\n";
  try {
    io::read_bag_topics(dir / "t.yaml");
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.yaml:2: radars: expected a list of topic names"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Rosbag, BadInputIsRefused) {
  const fs::path dir = test::temp_dir("rosbag");
  small_sequence(dir / "seq");
  // a negative time cannot become a ROS time: refused (here by imu.csv's reader, with its line)
  {
    std::ofstream f(dir / "seq" / "imu.csv");
    f << "t_ns,wx,wy,wz,ax,ay,az\n-5,0,0,0,0,0,9.8\n";
  }
  try {
    io::write_sequence_to_bag(dir / "seq", dir / "s.bag");
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("imu.csv:2: negative timestamp -5"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "s.bag"));
  EXPECT_FALSE(fs::exists(dir / "s.bag.partial"));
  fs::remove(dir / "seq" / "imu.csv");
  io::write_sequence_to_bag(dir / "seq", dir / "s.bag");
  // truncated bags: the file named
  const std::string bytes = slurp(dir / "s.bag");
  for (double frac : {0.9, 0.5, 0.01}) {
    const fs::path cut = dir / "cut.bag";
    std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() * frac));
    fs::remove_all(dir / "back");
    fs::create_directories(dir / "back");
    try {
      io::read_bag_to_sequence(cut, dir / "back");
      ADD_FAILURE() << "expected an InputError at " << frac;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), cut.string()) << e.what();
    }
  }
  fs::remove_all(dir);
}
