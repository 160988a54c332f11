// LIBS: twist_events twist_io
// LABELS: unit
// The event front-end on real events: 19 ms of the Event Camera Dataset's dynamic_rotation
// (DAVIS240C, radial-tangential lens), a fast hand-held rotation with no measurable
// translation, so no radar: the mean of the estimates over the slice against the published
// reference (ST-PPP; an independent contrast maximisation agrees with it to 0.03 rad/s).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_util.h"
#include "twist/est/event_frontend.h"
#include "twist/io/events.h"

using namespace twist;
using namespace twist::est;

namespace {

struct Slice {
  CameraCalibration calib;
  std::vector<Event> events;
  Vec3 reference = Vec3::Zero();
};

// calib.txt: fx fy cx cy k1 k2 p1 p2 k3; reference_st_ppp.txt: idx t_ref t_end loss wx wy wz.
Slice load(const std::filesystem::path& dir) {
  Slice s;
  std::ifstream c(dir / "calib.txt");
  std::vector<double> k(5);
  c >> s.calib.fx >> s.calib.fy >> s.calib.cx >> s.calib.cy >> k[0] >> k[1] >> k[2] >> k[3] >> k[4];
  if (!c) throw std::runtime_error("cannot read " + (dir / "calib.txt").string());
  s.calib.width = 240;
  s.calib.height = 180;
  s.calib.distortion.model = "radtan";
  s.calib.distortion.coeffs = k;
  std::ifstream r(dir / "reference_st_ppp.txt");
  double idx, t0, t1, loss;
  r >> idx >> t0 >> t1 >> loss >> s.reference.x() >> s.reference.y() >> s.reference.z();
  if (!r) throw std::runtime_error("cannot read " + (dir / "reference_st_ppp.txt").string());
  s.events = io::read_all_events(dir / "events.txt", 240, 180);
  return s;
}

// The camera is the body here (T_B_C = identity), so w_B = w_C.
Vec3 mean_estimate(const Slice& s, const EventFrontEndOptions& o, std::size_t* n = nullptr) {
  EventFrontEnd fe(s.calib, o);
  fe.add_events(s.events);
  fe.flush();
  const auto est = fe.take_estimates();
  Vec3 m = Vec3::Zero();
  for (const auto& e : est) m += e.value;
  if (n) *n = est.size();
  return est.empty() ? Vec3::Constant(nan()) : Vec3(m / static_cast<double>(est.size()));
}

}  // namespace

TEST(EventFrontEndEcd, MeanAngularVelocityMatchesTheReference) {
  const auto dir = twist::test::shared_data("ecd-dynamic-rotation");
  if (dir.empty()) GTEST_SKIP() << "../shared/data/ecd-dynamic-rotation is absent (real data slice)";
  const Slice s = load(dir);
  ASSERT_EQ(s.events.size(), 30000u);
  std::size_t n = 0;
  const Vec3 m = mean_estimate(s, EventFrontEndOptions(), &n);
  const double err = (m - s.reference).norm();
  std::cout << "ECD dynamic_rotation: " << n << " estimates, mean w = " << m.transpose()
            << " rad/s, reference " << s.reference.transpose() << ", error " << err << " rad/s\n";
  ASSERT_GE(n, 6u);  // 2 ms slices over 19 ms, less the cold start and the stream's end
  EXPECT_LT(err, 0.25);  // the aim (0.5 required)
}

TEST(EventFrontEndEcd, AnswerDoesNotSwingWithNeighbourhoodWindowOrRate) {
  // The naive fit's answer moved with the neighbourhood size and the SAE window; the robust
  // one must stay within the aim for each of them.
  const auto dir = twist::test::shared_data("ecd-dynamic-rotation");
  if (dir.empty()) GTEST_SKIP() << "../shared/data/ecd-dynamic-rotation is absent (real data slice)";
  const Slice s = load(dir);
  struct Case {
    const char* name;
    EventFrontEndOptions o;
  };
  std::vector<Case> cases;
  for (int radius : {1, 2}) {
    for (double window : {0.01, 0.03, 0.05}) {
      Case c{radius == 1 ? "3x3" : "5x5", EventFrontEndOptions()};
      c.o.plane.radius = radius;
      c.o.sae.window_ns = s_to_ns(window);
      cases.push_back(c);
    }
  }
  for (double rate : {250.0, 1000.0}) {
    Case c{"rate", EventFrontEndOptions()};
    c.o.output_rate_hz = rate;
    cases.push_back(c);
  }
  Case adaptive{"adaptive window", EventFrontEndOptions()};
  adaptive.o.sae.adaptive = true;
  cases.push_back(adaptive);
  for (const auto& c : cases) {
    std::size_t n = 0;
    const Vec3 m = mean_estimate(s, c.o, &n);
    const double err = (m - s.reference).norm();
    std::cout << c.name << " radius " << c.o.plane.radius << " window " << c.o.sae.window_ns
              << " rate " << c.o.output_rate_hz << ": " << m.transpose() << " (" << n
              << " estimates), error " << err << "\n";
    EXPECT_LT(err, 0.25) << c.name;
  }
}

TEST(EventFrontEndEcd, NaiveFitIsVisiblyWorse) {
  // The naive trial, reproduced: per-event fits on arrival (no delay), the latest
  // stamps (no refractory filter), plain least squares. It must be clearly worse than the
  // default, which is what the robust pieces are for.
  const auto dir = twist::test::shared_data("ecd-dynamic-rotation");
  if (dir.empty()) GTEST_SKIP() << "../shared/data/ecd-dynamic-rotation is absent (real data slice)";
  const Slice s = load(dir);
  EventFrontEndOptions naive;
  naive.fit_delay_ns = 0;
  naive.fit_delay_px = 0;
  naive.refractory_px = 0;
  naive.sae.refractory_ns = 0;
  naive.plane.method = PlaneFitOptions::Method::kTrim;
  naive.plane.min_support = 4;
  naive.solver.loss = AngularSolveOptions::Loss::kNone;
  naive.solver.ransac_hypotheses = 0;
  std::size_t n = 0;
  const Vec3 m = mean_estimate(s, naive, &n);
  const double err_naive = m.allFinite() ? (m - s.reference).norm() : 1e9;
  const double err = (mean_estimate(s, EventFrontEndOptions()) - s.reference).norm();
  std::cout << "naive: " << m.transpose() << " (" << n << " estimates), error " << err_naive
            << " vs " << err << "\n";
  EXPECT_GT(err_naive, 2.0 * err);
}
