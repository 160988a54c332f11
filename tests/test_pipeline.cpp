// LIBS: twist_pipeline
// LABELS: unit
// The estimator over a sequence folder (radar-only synthetic sequences, and radar with the
// synthetic events of a moving plaid; the e2e tests run simulated sequences), the streaming
// Pipeline against run_estimator, the radar-to-body conversion and twist integration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>
#include <tuple>

#include "fixtures.h"
#include "h5_builder.h"
#include "test_util.h"
#include "twist/error.h"
#include "twist/est/event_frontend.h"
#include "twist/est/pipeline.h"
#include "twist/frames.h"
#include "twist/io/events.h"
#include "twist/io/sequence.h"
#include "twist/kinematics.h"

using namespace twist;
using namespace twist::est;
namespace fs = std::filesystem;

namespace {

// v_B(t) of the synthetic radar-only sequence.
Vec3 truth_v(double t) { return Vec3(2.0 + 0.5 * std::sin(t), -0.3 * std::cos(2 * t), 0.1 * t); }

// A radar-only sequence: static points around a radar at B's origin, d = -p_hat^T v_S, exact.
fs::path make_radar_sequence(const std::string& name, int dims, double outlier_fraction = 0.0) {
  const auto dir = test::temp_dir(name) / "seq";
  SequenceInfo info;
  info.duration_ns = 2 * kNsPerS;
  RadarCalibration rc;
  rc.name = "front";
  rc.dims = dims;
  rc.noise.doppler = 0.05;
  rc.noise.range = 0.05;
  rc.noise.azimuth = 0.005;
  rc.noise.elevation = 0.005;
  info.radars = {rc};
  io::write_sequence_info(dir / "sequence.yaml", info);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1), r(3, 40), z(0, 1);
  std::vector<RadarScan> scans;
  std::vector<GroundTruthSample> gt;
  for (TimeNs t = 0; t <= info.duration_ns; t += 50'000'000) {
    RadarScan s;
    s.t = t;
    const Vec3 v = truth_v(ns_to_s(t));
    for (int i = 0; i < 200; ++i) {
      const double az = 1.0 * u(rng), el = dims == 3 ? 0.25 * u(rng) : 0.0, range = r(rng);
      const Vec3 p = range * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      double d = -p.normalized().dot(dims == 3 ? v : Vec3(v.x(), v.y(), 0));
      // Outliers (moving objects, clutter): off by 1 to 4 m/s, far outside the inlier gate.
      if (z(rng) < outlier_fraction) d += (u(rng) > 0 ? 1 : -1) * (1.0 + 3.0 * z(rng));
      s.points.push_back(p);
      s.doppler.push_back(d);
      s.snr_db.push_back(20);
    }
    scans.push_back(s);
  }
  for (TimeNs t = 0; t <= info.duration_ns; t += 5'000'000) {
    GroundTruthSample g;
    g.t = t;
    g.v_B = truth_v(ns_to_s(t));
    gt.push_back(g);
  }
  io::write_radar_csv(dir / "radar.csv", scans);
  io::write_groundtruth_csv(dir / "groundtruth.csv", gt);
  return dir;
}


// The radar-only sequence plus a camera at B's origin and the events of a plaid (two gratings
// of log intensity) sliding across it at 80 px/s, 0.38 s of them.
CameraCalibration small_camera() {
  CameraCalibration cam = test::pinhole(96, 72, 80.0, 80.0, 47.5, 35.5);
  cam.time_offset_ns = 1'000'000;  // so that the body-clock merge matters
  return cam;
}

fs::path make_radar_event_sequence(const std::string& name) {
  const fs::path dir = make_radar_sequence(name, 3);
  SequenceInfo info = io::read_sequence_info(dir / "sequence.yaml");
  info.duration_ns = 400'000'000;
  info.camera = small_camera();
  io::write_sequence_info(dir / "sequence.yaml", info);
  const int W = info.camera->width, H = info.camera->height;
  const double k1 = 2 * M_PI / 17.0, k2 = 2 * M_PI / 23.0, speed = 80.0;
  const std::vector<Event> ev = test::crossing_events(W, H, 1e-4, 3800, 0.3, [&](double t, std::vector<double>& L) {
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        L[static_cast<std::size_t>(y * W + x)] =
            std::sin(k1 * (x - speed * t) + 0.3 * y) + std::sin(k2 * (0.6 * x + y - speed * t));
  });
  io::write_events(dir / "events.h5", ev);
  // Scans within the events' span only.
  std::vector<RadarScan> scans = io::read_radar_csv(dir / "radar.csv", info.radars);
  scans.erase(std::remove_if(scans.begin(), scans.end(), [&](const RadarScan& s) { return s.t > info.duration_ns; }),
              scans.end());
  io::write_radar_csv(dir / "radar.csv", scans);
  return dir;
}

// Feeds the sequence in body-clock order with the events cut into chunks of `chunk`, each cut
// again at the scans; every output taken as soon as it is produced.
void feed_in_chunks(Pipeline& p, const fs::path& seq, std::size_t chunk, const fs::path& out) {
  const SequenceInfo info = io::read_sequence_info(seq / "sequence.yaml");
  const std::vector<RadarScan> scans = io::read_radar_csv(seq / "radar.csv", info.radars);
  const std::vector<Event> ev = io::read_all_events(seq / "events.h5");
  const TimeNs off = info.camera->time_offset_ns;
  std::vector<VectorEstimate> lin, ang;
  std::vector<TwistSample> tw;
  auto take = [&] {
    for (auto& e : p.take_linear()) lin.push_back(e);
    for (auto& e : p.take_angular()) ang.push_back(e);
    for (auto& s : p.take_twist()) tw.push_back(s.sample());
  };
  std::size_t next = 0;
  for (std::size_t i = 0; i < ev.size();) {
    const std::size_t end = std::min(ev.size(), i + chunk);
    while (i < end) {
      const TimeNs scan_t = next < scans.size() ? scans[next].t : INT64_MAX;
      std::size_t j = i;
      while (j < end && ev[j].t + off < scan_t) ++j;
      p.feed_events(ev.data() + i, j - i);
      i = j;
      if (i < end) p.feed_scan(scans[next++]);
      take();
    }
  }
  while (next < scans.size()) p.feed_scan(scans[next++]);
  p.finish();
  take();
  fs::create_directories(out);
  io::write_vector_estimates(out / "front_linear.csv", lin);
  io::write_vector_estimates(out / "front_angular.csv", ang, io::VectorKind::kAngular);
  io::write_twist_csv(out / "twist.csv", tw);
}

}  // namespace

TEST(Pipeline, RadarOnlyExactScansGiveExactFrontEnd) {
  const auto seq = make_radar_sequence("pipe_exact", 3);
  const auto out = seq.parent_path() / "est";
  EstimatorOptions opt;
  opt.progress = false;
  const auto sum = run_estimator(seq, out, opt);
  EXPECT_EQ(sum.scans, 41u);
  EXPECT_EQ(sum.scans_ok, 41u);
  const auto lin = io::read_vector_estimates(out / "front_linear.csv");
  ASSERT_EQ(lin.size(), 41u);
  for (const auto& e : lin) EXPECT_LT((e.value - truth_v(ns_to_s(e.t))).norm(), 1e-9) << e.t;
  EXPECT_FALSE(fs::exists(out / "front_angular.csv"));  // no events: no file, not an empty one
  // One radar cannot observe w_B: the smoother writes NaN for it, never a made-up zero.
  const auto tw = io::read_twist_csv(out / "twist.csv");
  ASSERT_GT(tw.size(), 300u);
  for (const auto& s : tw) {
    EXPECT_TRUE(std::isnan(s.w.x()) && std::isnan(s.w.y()) && std::isnan(s.w.z())) << s.t;
  }
  // The smoothed v_B follows the truth (a smooth signal sampled at 20 Hz, 20 ms knots).
  double worst = 0;
  for (const auto& s : tw) worst = std::max(worst, (s.v - truth_v(ns_to_s(s.t))).norm());
  EXPECT_LT(worst, 5e-3);
  EXPECT_TRUE(fs::exists(out / "trajectory_tum.txt"));
}

TEST(Pipeline, TwoDimensionalRadarMarksVzUnobservable) {
  const auto seq = make_radar_sequence("pipe_2d", 2);
  const auto out = seq.parent_path() / "est";
  EstimatorOptions opt;
  opt.progress = false;
  opt.run_smoother = false;
  run_estimator(seq, out, opt);
  const auto lin = io::read_vector_estimates(out / "front_linear.csv");
  ASSERT_EQ(lin.size(), 41u);
  for (const auto& e : lin) {
    const Vec3 v = truth_v(ns_to_s(e.t));
    EXPECT_NEAR(e.value.x(), v.x(), 1e-9);
    EXPECT_NEAR(e.value.y(), v.y(), 1e-9);
    EXPECT_TRUE(std::isnan(e.value.z()));
  }
  EXPECT_FALSE(fs::exists(out / "twist.csv"));
}

TEST(Pipeline, OutliersDoNotMoveTheFrontEnd) {
  const auto seq = make_radar_sequence("pipe_outliers", 3, 0.3);
  const auto out = seq.parent_path() / "est";
  EstimatorOptions opt;
  opt.progress = false;
  opt.run_smoother = false;
  run_estimator(seq, out, opt);
  for (const auto& e : io::read_vector_estimates(out / "front_linear.csv")) {
    EXPECT_LT((e.value - truth_v(ns_to_s(e.t))).norm(), 1e-9) << e.t;
  }
}

TEST(Pipeline, BadInputNamesTheFileAndWritesNothing) {
  const auto seq = make_radar_sequence("pipe_bad", 3);
  const auto out = seq.parent_path() / "est";
  std::ofstream(seq / "radar.csv", std::ios::app) << "1,0,1,2,3\n";
  EstimatorOptions opt;
  opt.progress = false;
  try {
    run_estimator(seq, out, opt);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((seq / "radar.csv").string() + ":"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out / "front_linear.csv"));
  fs::remove(seq / "radar.csv");
  EXPECT_THROW(run_estimator(seq, out, opt), InputError);  // nothing to estimate from
  EXPECT_THROW(run_estimator(seq.parent_path() / "missing", out, opt), InputError);
}

// Degenerate inputs (issue 19): an input that is there but gives nothing is a warning that
// names it, the other inputs still give their outputs; nothing at all to use is an error.
TEST(Pipeline, EmptyInputsWarnOrRefuseByName) {
  const auto seq = make_radar_event_sequence("pipe_empty");
  EstimatorOptions opt;
  opt.progress = false;
  auto has = [](const std::vector<std::string>& w, const std::string& words) {
    for (const auto& s : w)
      if (s.find(words) != std::string::npos) return true;
    return false;
  };
  // Empty event file: linear velocity and twist still come from the radar.
  fs::remove(seq / "events.h5");
  std::ofstream(seq / "events.txt").close();
  const auto out = seq.parent_path() / "est_no_events";
  EstimatorSummary s = run_estimator(seq, out, opt);
  EXPECT_TRUE(has(s.warnings, (seq / "events.txt").string() + ": no events")) << ::testing::PrintToString(s.warnings);
  EXPECT_GT(io::read_vector_estimates(out / "front_linear.csv").size(), 5u);
  EXPECT_TRUE(io::read_vector_estimates(out / "front_angular.csv", io::VectorKind::kAngular).empty());
  EXPECT_GT(io::read_twist_csv(out / "twist.csv").size(), 10u);
  // A radar.csv without detections beside the empty event file: nothing to estimate from.
  io::write_radar_csv(seq / "radar.csv", {});
  try {
    run_estimator(seq, seq.parent_path() / "est_nothing", opt);
    FAIL() << "an empty radar.csv and an empty event file were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nothing to estimate from"), std::string::npos) << e.what();
  }
  // Data shorter than one knot spacing (one scan): a warning that says so beside the one sample.
  const auto shortseq = make_radar_sequence("pipe_short", 3);
  std::vector<RadarScan> scans = io::read_radar_csv(shortseq / "radar.csv", io::read_sequence_info(shortseq / "sequence.yaml").radars);
  scans.resize(1);
  io::write_radar_csv(shortseq / "radar.csv", scans);
  s = run_estimator(shortseq, shortseq.parent_path() / "est", opt);
  EXPECT_TRUE(has(s.warnings, "less than one knot spacing")) << ::testing::PrintToString(s.warnings);
  EXPECT_LE(s.twist_samples, 1u);
}

// The progress bar redraws itself with carriage returns: into a log (stderr to a file) it writes
// nothing, on a terminal (a pseudo-terminal from script(1), in every Debian) it shows. The
// sequence lasts 3 s, over the bar's 2 s threshold.
TEST(Pipeline, ProgressBarOnlyOnATerminal) {
  const fs::path seq = make_radar_sequence("pipe_progress", 3);
  SequenceInfo info = io::read_sequence_info(seq / "sequence.yaml");
  info.duration_ns = 3 * kNsPerS;
  io::write_sequence_info(seq / "sequence.yaml", info);
  const fs::path dir = seq.parent_path();
  const std::string args = "twist-estimate --seq " + seq.string() + " --out " + (dir / "est").string();
  const std::string cmd = std::string(TWIST_BIN_DIR) + "/" + args + " > " + (dir / "out.txt").string() + " 2> " +
                          (dir / "err.txt").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << test::slurp(dir / "err.txt");
  ASSERT_TRUE(fs::exists(dir / "est" / "twist.csv"));
  EXPECT_EQ(test::slurp(dir / "err.txt").find('\r'), std::string::npos) << test::slurp(dir / "err.txt");
  EXPECT_EQ(test::slurp(dir / "out.txt").find('\r'), std::string::npos);
  if (std::system("script --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no script(1) for a terminal";
  const std::string tty = "script -qec '" + std::string(TWIST_BIN_DIR) + "/" + args + "' /dev/null > " +
                          (dir / "tty.txt").string() + " 2>&1 < /dev/null";
  ASSERT_EQ(std::system(tty.c_str()), 0) << test::slurp(dir / "tty.txt");
  const std::string shown = test::slurp(dir / "tty.txt");
  EXPECT_NE(shown.find("\r[#"), std::string::npos) << shown;  // the scans reach 2 s of the 3: the bar to 66%
  EXPECT_NE(shown.find("66%"), std::string::npos) << shown;
}

// A sequence folder whose events.h5 is a DSEC file (t in us from t_offset, ms_to_idx) runs as it
// is, the layout found from the file: the estimate is the one of the same events (times on the
// microsecond) in the project's layout, byte for byte. Forced to M3ED, the run names the file.
TEST(Pipeline, DsecEventsFileInASequenceFolderJustWorks) {
  const fs::path seq = make_radar_event_sequence("pipe_dsec");
  std::vector<Event> ev = io::read_all_events(seq / "events.h5");
  const std::int64_t offset_us = 50;  // the events start 50 us after the body clock's 0
  std::vector<std::uint32_t> t;
  std::vector<std::uint16_t> x, y;
  std::vector<std::uint8_t> p;
  for (auto& e : ev) {
    e.t = e.t / 1000 * 1000 + offset_us * 1000;
    t.push_back(static_cast<std::uint32_t>(e.t / 1000 - offset_us));
    x.push_back(e.x);
    y.push_back(e.y);
    p.push_back(e.p > 0 ? 1 : 0);
  }
  io::write_events(seq / "events.h5", ev);
  const fs::path dsec = seq.parent_path() / "dsec";
  fs::create_directories(dsec);
  for (const char* f : {"sequence.yaml", "radar.csv"}) fs::copy_file(seq / f, dsec / f);
  test::H5Builder(dsec / "events.h5").put("/events/t", t).put("/events/x", x).put("/events/y", y).put("/events/p", p)
      .scalar("/t_offset", offset_us).put("/ms_to_idx", test::ms_index(t));
  EstimatorOptions opt;
  opt.progress = false;
  const fs::path out = seq.parent_path();
  const EstimatorSummary a = run_estimator(seq, out / "est_twist", opt);
  const EstimatorSummary b = run_estimator(dsec, out / "est_dsec", opt);
  EXPECT_EQ(b.events, ev.size());
  EXPECT_EQ(a.events, b.events);
  ASSERT_GT(b.angular_estimates, 5u);
  for (const char* f : {"front_linear.csv", "front_angular.csv", "twist.csv"})
    EXPECT_EQ(test::slurp(out / "est_dsec" / f), test::slurp(out / "est_twist" / f)) << f;
  opt.events_format = io::EventsFormat::kM3ed;
  EXPECT_THROW(
      {
        try {
          run_estimator(dsec, out / "est_m3ed", opt);
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find((dsec / "events.h5").string() + ":/prophesee/left: group is missing"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      InputError);
}

TEST(Pipeline, ConfigFileErrorsNameTheFile) {
  const auto dir = test::temp_dir("pipe_cfg");
  std::ofstream(dir / "c.yaml") << "pipeline:\n  use_radar: false\nradr:\n  x: 1\n";
  try {
    EstimatorOptions::from_yaml_file(dir / "c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.yaml:3: radr: unknown key (known: preset, pipeline, radar, events, smoother, mount_yaw)"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "d.yaml") << "pipeline:\n  use_radar: false\n  run_smoother: false\n";
  const auto o = EstimatorOptions::from_yaml_file(dir / "d.yaml");
  EXPECT_FALSE(o.use_radar);
  EXPECT_FALSE(o.run_smoother);
  EXPECT_TRUE(o.use_events);
}

// The streaming class gives run_estimator's files byte for byte however the events are cut,
// since its batches are set by the merged stream (scans, event_chunk, the output period).
TEST(Pipeline, StreamFedInChunksGivesRunEstimatorsOutput) {
  const fs::path seq = make_radar_event_sequence("pipe_stream");
  const fs::path est = seq.parent_path() / "est";
  EstimatorOptions opt;
  opt.progress = false;
  opt.event_chunk = 20000;  // several read chunks in the sequence
  const EstimatorSummary sum = run_estimator(seq, est, opt);
  ASSERT_GT(sum.events, 3u * opt.event_chunk);
  ASSERT_GT(sum.angular_estimates, 50u);
  ASSERT_GT(sum.twist_samples, 20u);
  const SequenceInfo info = io::read_sequence_info(seq / "sequence.yaml");
  for (const std::size_t chunk : {std::size_t{1}, std::size_t{777}, std::size_t{20000}, std::size_t{1} << 20}) {
    Pipeline p(info.camera, info.radars, opt);
    const fs::path out = seq.parent_path() / ("stream_" + std::to_string(chunk));
    feed_in_chunks(p, seq, chunk, out);
    for (const char* f : {"front_linear.csv", "front_angular.csv", "twist.csv"}) {
      EXPECT_EQ(test::slurp(out / f), test::slurp(est / f)) << f << " with chunks of " << chunk;
    }
    EXPECT_EQ(p.summary().events, sum.events);
    EXPECT_EQ(p.summary().twist_samples, sum.twist_samples);
  }
}

TEST(Pipeline, StreamQueriesTheSmootherAndCountsImu) {
  const fs::path seq = make_radar_sequence("pipe_query", 3);
  SequenceInfo info = io::read_sequence_info(seq / "sequence.yaml");
  info.camera = small_camera();
  EstimatorOptions opt;
  opt.progress = false;
  Pipeline p(info.camera, info.radars, opt);
  EXPECT_TRUE(p.runs_radar() && p.runs_events() && p.runs_smoother());
  EXPECT_THROW(p.twist_at(0), std::out_of_range);  // no update yet
  for (const auto& s : io::read_radar_csv(seq / "radar.csv", info.radars)) p.feed_scan(s);
  p.feed_imu({{0, Vec3::Zero(), Vec3(0, 0, 9.81)}, {5'000'000, Vec3::Zero(), Vec3(0, 0, 9.81)}});
  EXPECT_EQ(p.summary().imu_samples, 2u);
  p.finish();
  ASSERT_LT(p.query_begin_ns(), p.query_end_ns());
  const TimeNs t = (p.query_begin_ns() + p.query_end_ns()) / 2;
  EXPECT_LT((p.twist_at(t).v - truth_v(ns_to_s(t))).norm(), 5e-3);
  EXPECT_THROW(p.feed_scan({}), std::logic_error);  // after finish()
  EstimatorOptions front_only = opt;
  front_only.run_smoother = false;
  EXPECT_THROW(Pipeline(info.camera, info.radars, front_only).twist_at(0), std::logic_error);
}

// The gyro through the pipeline, radar only (a 3-D radar at B's origin sees no rotation): the
// gyro gives w_B; an axis at the stated full scale is a bound, not a rate, so it is left out
// and, with nothing else measuring it, w_x is NaN rather than the clipped 1 rad/s; with
// use_imu false the IMU is only counted.
TEST(Pipeline, AccelerometerFollowsItsGyroSampleWhenAskedAndItsClippedAxesAreLeftOut) {
  // Counting only (the residual itself is checked in test_smoother): with use_accelerometer every
  // accelerometer sample whose gyro sample is whole goes in after it; an axis at acc_range is left
  // out; a sample whose gyro clipped is not fused (the attitude is lost); off, none is fused.
  const fs::path seq = make_radar_sequence("pipe_accel", 3);
  const SequenceInfo info = io::read_sequence_info(seq / "sequence.yaml");
  ImuCalibration imu;
  imu.rate_hz = 200.0;
  imu.gyro_noise = 3.4e-4;
  imu.acc_noise = 4e-3;
  imu.gyro_range = 1.0;
  imu.acc_range = 9.0;
  auto run = [&](const EstimatorOptions& opt) {
    Pipeline p(std::nullopt, info.radars, opt, imu);
    const auto scans = io::read_radar_csv(seq / "radar.csv", info.radars);
    std::size_t k = 0, n = 0;
    for (TimeNs t = 0; t <= info.duration_ns; t += 5'000'000, ++n) {
      for (; k < scans.size() && scans[k].t <= t; ++k) p.feed_scan(scans[k]);
      // Every 10th sample the gyro clips on x; every 4th the accelerometer's z reads 9.81 > 9.
      const Vec3 g(n % 10 == 0 ? 1.0 : 0.2, -0.1, 0.05);
      const Vec3 a(0.1, 0.0, n % 4 == 0 ? 9.81 : 8.5);
      p.feed_imu({{t, g, a}});
      p.take_twist();
    }
    p.finish();
    p.take_twist();
    return p.summary();
  };
  EstimatorOptions opt;
  opt.progress = false;
  opt.use_accelerometer = true;
  const EstimatorSummary sum = run(opt);
  EXPECT_EQ(sum.imu_samples, 401u);
  EXPECT_EQ(sum.gyro_fused, 401u);
  EXPECT_EQ(sum.gyro_saturated, 41u);
  EXPECT_EQ(sum.accel_saturated, 101u);
  EXPECT_EQ(sum.accel_fused, 401u - 41u);
  opt.use_accelerometer = false;
  const EstimatorSummary off = run(opt);
  EXPECT_EQ(off.accel_fused, 0u);
  EXPECT_EQ(off.gyro_fused, 401u);
}

TEST(Pipeline, GyroIsFusedAndItsSaturatedAxisLeftOut) {
  const fs::path seq = make_radar_sequence("pipe_gyro", 3);
  const SequenceInfo info = io::read_sequence_info(seq / "sequence.yaml");
  ImuCalibration imu;
  imu.rate_hz = 200.0;
  imu.gyro_noise = 3.4e-4;
  imu.gyro_range = 1.0;
  imu.T_B_S.q = Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  const Vec3 w_true(1.5, -0.2, 0.1);  // x beyond the full scale
  const Mat3 R_SB = imu.T_B_S.R().transpose();
  auto run = [&](const EstimatorOptions& opt) {
    Pipeline p(std::nullopt, info.radars, opt, imu);
    std::vector<TwistEstimate> out;
    const auto scans = io::read_radar_csv(seq / "radar.csv", info.radars);
    std::size_t k = 0;
    for (TimeNs t = 0; t <= info.duration_ns; t += 5'000'000) {
      for (; k < scans.size() && scans[k].t <= t; ++k) p.feed_scan(scans[k]);
      Vec3 g = R_SB * w_true;
      for (int i = 0; i < 3; ++i) g[i] = std::clamp(g[i], -imu.gyro_range, imu.gyro_range);
      p.feed_imu({{t, g, Vec3(0, 0, 9.81)}});
      for (const auto& e : p.take_twist()) out.push_back(e);
    }
    p.finish();
    for (const auto& e : p.take_twist()) out.push_back(e);
    return std::make_pair(out, p.summary());
  };
  EstimatorOptions opt;
  opt.progress = false;
  const auto [out, sum] = run(opt);
  EXPECT_EQ(sum.imu_samples, 401u);
  EXPECT_EQ(sum.gyro_fused, 401u);
  // The IMU's x axis sees R_SB w: which of its axes clip is known from the sample.
  const Vec3 g = R_SB * w_true;
  std::size_t clipped_axes = 0;
  for (int i = 0; i < 3; ++i) clipped_axes += std::abs(g[i]) >= 1.0;
  ASSERT_EQ(clipped_axes, 1u);
  EXPECT_EQ(sum.gyro_saturated, 401u);
  ASSERT_GT(out.size(), 300u);
  const TwistEstimate& e = out[out.size() / 2];
  // The two unclipped IMU axes give w_B along them; the clipped one is unobserved: so w_B is
  // known only in the plane they span, and NaN where it needs the clipped axis.
  EXPECT_LT((e.v - truth_v(ns_to_s(e.t))).norm(), 0.01);
  EXPECT_TRUE(std::isnan(e.w.x()) || std::isnan(e.w.y())) << e.w.transpose();
  EXPECT_FALSE(std::abs(e.w.x() - 1.0) < 0.1);  // never the clipped value
  // w_z rests on the gyro alone: exact samples, its bias at the prior's mean (0), its sigma the
  // prior's (0.1 rad/s).
  EXPECT_NEAR(e.w.z(), w_true.z(), 1e-3);
  EXPECT_NEAR(std::sqrt(e.cov(5, 5)), opt.smoother.gyro_bias_prior_sigma, 0.01);
  // use_imu false: counted, not fused.
  opt.use_imu = false;
  const auto [out2, sum2] = run(opt);
  EXPECT_EQ(sum2.imu_samples, 401u);
  EXPECT_EQ(sum2.gyro_fused, 0u);
}

// Bad input throws InputError saying which stream, which item and what is wrong.
TEST(Pipeline, StreamBadInputGetsClearErrors) {
  SequenceInfo info;
  info.radars.resize(1);
  info.camera = small_camera();
  EstimatorOptions opt;
  opt.progress = false;
  auto message = [&](auto&& feed) {
    Pipeline p(info.camera, info.radars, opt);
    try {
      feed(p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto has = [](const std::string& m, const std::string& part) { return m.find(part) != std::string::npos; };
  // Unsorted events, across two calls too.
  const std::vector<Event> a = {{2000, 1, 1, 1}, {1000, 2, 2, 1}};
  std::string m = message([&](Pipeline& p) { p.feed_events(a); });
  EXPECT_TRUE(has(m, "event 1") && has(m, "time goes back")) << m;
  m = message([&](Pipeline& p) {
    p.feed_events(a.data(), 1);
    p.feed_events(a.data() + 1, 1);
  });
  EXPECT_TRUE(has(m, "time goes back")) << m;
  m = message([&](Pipeline& p) { p.feed_events({{0, 500, 1, 1}}); });
  EXPECT_TRUE(has(m, "outside the 96 x 72 sensor")) << m;
  // A scan for a radar the calibration does not have; NaN in a scan; a radar going back.
  RadarScan s;
  s.t = 100;
  s.radar = 3;
  s.points = {Vec3(5, 0, 0)};
  s.doppler = {-1.0};
  m = message([&](Pipeline& p) { p.feed_scan(s); });
  EXPECT_TRUE(has(m, "t_ns 100") && has(m, "radar 3 is not one of the 1 radars")) << m;
  s.radar = 0;
  s.doppler = {nan()};
  m = message([&](Pipeline& p) { p.feed_scan(s); });
  EXPECT_TRUE(has(m, "detection 0 is not finite")) << m;
  s.doppler = {-1.0, 2.0};
  m = message([&](Pipeline& p) { p.feed_scan(s); });
  EXPECT_TRUE(has(m, "1 points but 2 Doppler values")) << m;
  s.doppler = {-1.0};
  m = message([&](Pipeline& p) {
    p.feed_scan(s);
    s.t = 50;
    p.feed_scan(s);
  });
  EXPECT_TRUE(has(m, "t_ns 50") && has(m, "time goes back")) << m;
  // NaN and disorder in the IMU samples.
  m = message([&](Pipeline& p) { p.feed_imu({{10, Vec3(0, nan(), 0), Vec3::Zero()}}); });
  EXPECT_TRUE(has(m, "imu") && has(m, "not finite")) << m;
  m = message([&](Pipeline& p) { p.feed_imu({{10, Vec3::Zero(), Vec3::Zero()}, {5, Vec3::Zero(), Vec3::Zero()}}); });
  EXPECT_TRUE(has(m, "time goes back")) << m;
  // Events without a camera.
  Pipeline blind(std::nullopt, info.radars, opt);
  EXPECT_FALSE(blind.runs_events());
  EXPECT_THROW(blind.feed_events(a.data(), 1), InputError);
}

TEST(Pipeline, RadarToBodyWithLeverArm) {
  const Pose T_B_S{Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ())), Vec3(1.0, 0.5, 0.2)};
  const Vec3 v_B(3, -1, 0.5), w_B(0.1, -0.2, 0.7);
  // v_S = R_BS^T (v_B + w_B x t_BS) inverted.
  const Vec3 v_S = T_B_S.R().transpose() * (v_B + w_B.cross(T_B_S.t));
  const VectorEstimate e = radar_to_body(5, v_S, Mat3::Identity() * 0.01, T_B_S, w_B);
  EXPECT_LT((e.value - v_B).norm(), 1e-12);
  EXPECT_LT((e.cov - Mat3::Identity() * 0.01).norm(), 1e-15);
  // A 2-D radar mounted with yaw only: vz NaN stays in z alone.
  Vec3 v2 = v_S;
  v2.z() = nan();
  Mat3 c2 = Mat3::Identity() * 0.01;
  c2(2, 2) = nan();
  const VectorEstimate f = radar_to_body(5, v2, c2, T_B_S, w_B);
  EXPECT_TRUE(std::isnan(f.value.z()));
  EXPECT_TRUE(std::isfinite(f.value.x()) && std::isfinite(f.value.y()));
  EXPECT_TRUE(std::isfinite(f.cov(0, 1)));
}

// A solve's flows as smoother residuals: grouped by patch, stamped at their mean time, sigma the
// normal speed's (var(s) = n^T cov_g n / |g|^4) times the solve's sigma0, and only the inliers
// stamped after what an earlier window handed over.
TEST(Pipeline, FlowPatchesKeepNewInliersOnceWithScaledSigmas) {
  std::vector<FlowMeasurement> flows;
  for (int i = 0; i < 6; ++i) {
    FlowMeasurement f;
    f.t = 100 * (i + 1);
    f.x = Vec2(0.01 * i, -0.02 * i);
    f.g = Vec2(0.3, 0.4);  // |g| = 0.5: s = 2, n = (0.6, 0.8)
    f.cov_g = 1e-4 * Mat2::Identity();
    f.patch = i < 3 ? 7 : 9;
    flows.push_back(f);
  }
  const Pose T_B_C{Quat(Eigen::AngleAxisd(0.2, Vec3::UnitX())), Vec3(0.1, 0, 0)};
  const auto all = flow_patches(flows, T_B_C);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].flows.size(), 3u);
  EXPECT_EQ(all[0].t, 200);  // mean of 100, 200, 300
  EXPECT_NEAR(all[0].flows[0].s, 2.0, 1e-12);
  EXPECT_LT((all[0].flows[0].n - Vec2(0.6, 0.8)).norm(), 1e-12);
  EXPECT_NEAR(all[0].flows[0].sigma, std::sqrt(1e-4 / std::pow(0.25, 2)), 1e-12);
  EXPECT_LT((all[1].T_B_C.t - T_B_C.t).norm(), 1e-15);
  // Flow 4 an outlier, everything up to t = 200 handed over before, sigma0 = 3.
  std::vector<std::uint8_t> inlier = {1, 1, 1, 1, 0, 1};
  const auto fresh = flow_patches(flows, T_B_C, &inlier, 3.0, 200);
  ASSERT_EQ(fresh.size(), 2u);
  EXPECT_EQ(fresh[0].flows.size(), 1u);  // flow 2 (t = 300)
  EXPECT_EQ(fresh[0].t, 300);
  EXPECT_EQ(fresh[1].flows.size(), 2u);  // flows 3 and 5
  EXPECT_EQ(fresh[1].t, 500);
  EXPECT_NEAR(fresh[1].flows[0].sigma, 3.0 * all[1].flows[0].sigma, 1e-12);
  // Nothing new: no patches at all.
  EXPECT_TRUE(flow_patches(flows, T_B_C, &inlier, 1.0, 600).empty());
}

TEST(Pipeline, IntegrateConstantTwistIsAHelix) {
  // Constant v_B, w_B = w e_z: a helix of radius |v_xy| / w about z.
  std::vector<TwistSample> tw;
  const Vec3 v(1.0, 0, 0.2), w(0, 0, 0.5);
  for (int i = 0; i <= 2000; ++i) tw.push_back({static_cast<TimeNs>(i) * 1'000'000, v, w});
  const auto poses = integrate_twist(tw);
  ASSERT_EQ(poses.size(), tw.size());
  const double T = 2.0, R = 1.0 / 0.5;
  const Vec3 expected(R * std::sin(0.5 * T), R * (1 - std::cos(0.5 * T)), 0.2 * T);
  EXPECT_LT((poses.back().T.t - expected).norm(), 1e-6);
  EXPECT_NEAR(Eigen::AngleAxisd(poses.back().T.q).angle(), 1.0, 1e-9);
}

namespace {

// A car: B at the rear axle, which does not slip sideways (v_B = (s, 0, 0)), with three level
// 2-D radars whose true mounts are turned from their stated yaw by `yaw_error` (rad). Static
// points in each radar's field of view; Doppler d = -h^T v_S with v_S from the true mount, plus
// N(0, sd). The Doppler noise is left unstated.
struct CarRun {
  std::vector<RadarCalibration> stated;
  std::vector<RadarScan> scans;
  std::vector<double> yaw_error;
};

CarRun make_car(double sd, double outlier_fraction, std::uint64_t seed) {
  CarRun c;
  const double deg = M_PI / 180.0;
  struct Mount {
    const char* name;
    Vec3 t;
    double yaw, error;
  };
  const Mount mounts[] = {{"front", {3.4, 0.0, 0.5}, 0.0, 0.5 * deg},
                          {"left", {2.4, 0.8, 0.8}, 90 * deg, -1.0 * deg},
                          {"rear_right", {-0.56, -0.6, 0.5}, -170 * deg, 0.8 * deg}};
  std::vector<Mat3> R_true;
  for (const auto& m : mounts) {
    RadarCalibration rc;
    rc.name = m.name;
    rc.dims = 2;
    rc.T_B_S.t = m.t;
    rc.T_B_S.q = Quat(Eigen::AngleAxisd(m.yaw, Vec3::UnitZ()));
    rc.noise.doppler = nan();
    c.stated.push_back(rc);
    c.yaw_error.push_back(m.error);
    R_true.push_back(Eigen::AngleAxisd(m.yaw + m.error, Vec3::UnitZ()).toRotationMatrix());
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), ur(5, 50), z(0, 1);
  std::normal_distribution<double> g(0, 1);
  // 13 Hz per radar, phases 0, 25 and 50 ms; 20 s.
  for (TimeNs t0 = 0; t0 < 20 * kNsPerS; t0 += 77'000'000) {
    for (int k = 0; k < 3; ++k) {
      const TimeNs t = t0 + k * 25'000'000;
      const double ts = ns_to_s(t);
      const Vec3 v(6.0 + 2.0 * std::sin(0.4 * ts), 0.0, 0.0), w(0.0, 0.0, 0.15 * std::sin(0.3 * ts));
      const Vec3 v_S = R_true[static_cast<std::size_t>(k)].transpose() * (v + w.cross(mounts[k].t));
      RadarScan s;
      s.t = t;
      s.radar = k;
      for (int i = 0; i < 60; ++i) {
        const double az = 1.0 * u(rng), r = ur(rng);
        const Vec3 p(r * std::cos(az), r * std::sin(az), 0.0);
        double d = -p.normalized().dot(v_S) + sd * g(rng);
        if (z(rng) < outlier_fraction) d += (u(rng) > 0 ? 1 : -1) * (1.0 + 3.0 * z(rng));
        s.points.push_back(p);
        s.doppler.push_back(d);
      }
      c.scans.push_back(s);
    }
  }
  return c;
}

std::vector<EstimatorSummary::FoundYaw> run_car(const CarRun& c, EstimatorOptions opt) {
  opt.progress = false;
  Pipeline p(std::nullopt, c.stated, opt);
  for (const auto& s : c.scans) p.feed_scan(s);
  p.finish();
  return p.summary().mount_yaw;
}

}  // namespace

// calibrate_mount_yaw finds each radar's mount yaw error without a ground truth, from the other
// radars and the no-slip rear axle. A group's scans are up to 50 ms apart while its twist is
// taken as one: at this drive's yaw acceleration (up to 0.045 rad/s^2) the front mount's lateral
// velocity moves by 0.045 * 0.05 * 3.4 = 0.008 m/s in that time, 0.07 deg at 6 m/s. That bounds
// the exact case, where nothing else is wrong; the Doppler noise (0.1 m/s on 60 detections a scan,
// about 0.003 rad a scan, 0.01 deg over ~250 groups) and 20% outliers (movers off by 1-4 m/s)
// stay inside it. Off (the default), nothing is estimated; one radar alone, nothing either (a
// turned mount and a yaw rate look alike).
TEST(Pipeline, MountYawOfAVehiclesRadarsIsFoundWithoutGroundTruth) {
  const double deg = M_PI / 180.0;
  EstimatorOptions opt = EstimatorOptions::vehicle();
  ASSERT_TRUE(opt.calibrate_mount_yaw);
  for (const auto& [sd, outliers, bound] : {std::tuple{0.0, 0.0, 0.07}, {0.1, 0.0, 0.07}, {0.1, 0.2, 0.07}}) {
    const CarRun car = make_car(sd, outliers, 3);
    const auto found = run_car(car, opt);
    ASSERT_EQ(found.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      std::printf("[ metric ] mount yaw, Doppler sd %.2f, %.0f%% outliers, %s: found %+.4f +- %.4f deg, true %+.4f deg\n",
                  sd, 100 * outliers, found[k].radar.c_str(), found[k].yaw / deg, found[k].sigma / deg, car.yaw_error[k] / deg);
      EXPECT_TRUE(found[k].applied);
      EXPECT_NEAR(found[k].yaw / deg, car.yaw_error[k] / deg, bound) << found[k].radar << " sd " << sd;
    }
  }
  const CarRun car = make_car(0.1, 0.0, 4);
  EstimatorOptions off;
  EXPECT_TRUE(run_car(car, off).empty());
  CarRun alone = car;
  alone.stated.resize(1);
  alone.scans.erase(std::remove_if(alone.scans.begin(), alone.scans.end(), [](const RadarScan& s) { return s.radar != 0; }),
                    alone.scans.end());
  const auto single = run_car(alone, opt);
  ASSERT_EQ(single.size(), 1u);
  EXPECT_FALSE(single[0].applied);
  EXPECT_TRUE(std::isnan(single[0].yaw));
}
