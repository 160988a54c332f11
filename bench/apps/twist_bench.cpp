// twist-bench: the paper's tables on synthetic twins (accuracy), the angular-rate sweep
// (stress), the speed of every part (speed), and the event front-end's normal flows against the
// scene's true motion field (flowcheck).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include <mujoco/mujoco.h>

#include "twist/error.h"
#include "twist/io/text.h"
#include "twist/est/angular_velocity.h"
#include "twist/est/event_frontend.h"
#include "twist/est/pipeline.h"
#include "twist/eval/metrics.h"
#include "twist/eval/plot.h"
#include "twist/frames.h"
#include "twist/gen/sequence_gen.h"
#include "twist/gen/trajectories.h"
#include "twist/io/events.h"
#include "twist/io/sequence.h"
#include "twist/sim/world.h"

namespace fs = std::filesystem;
using namespace twist;

namespace {

using Clock = std::chrono::steady_clock;

std::string machine_name() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto c = line.find(':');
      return line.substr(c + 2) + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
    }
  }
  return "unknown machine";
}

// Generates the sequence unless a complete one made with the same options is there already:
// the generator's full configuration (presets resolved) is kept beside it as DIR.options.yaml,
// so that a sequence from older defaults (sensor models change) is made again, not reused.
void ensure_sequence(const gen::GenOptions& o, const fs::path& dir, bool quiet) {
  std::ostringstream config;
  o.print(config);
  fs::path stamp = dir;
  stamp += ".options.yaml";
  if (fs::exists(dir / "sequence.yaml") && fs::exists(stamp)) {
    std::ifstream in(stamp);
    std::stringstream old;
    old << in.rdbuf();
    if (old.str() == config.str()) return;
  }
  if (!quiet) std::cout << "  generating " << dir.string() << " ..." << std::flush;
  fs::remove(stamp);
  const auto s = gen::generate_sequence(o, dir);
  std::ofstream(stamp) << config.str();
  if (!quiet) std::cout << " " << s.frames << " frames, " << s.events << " events, " << s.wall_s << " s\n";
}

struct MethodResult {
  double lin = nan(), ang = nan();
};

// One estimator run; returns its report.
eval::Report run(const fs::path& seq, const fs::path& out, const est::EstimatorOptions& opt,
                 const std::vector<GroundTruthSample>& gt, est::EstimatorSummary* summary = nullptr) {
  const auto s = est::run_estimator(seq, out, opt);
  if (summary) *summary = s;
  return eval::evaluate(gt, io::read_estimate(out));
}

std::string cell(double v) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << v;
  return s.str();
}

const char* kMethods[] = {"radar LS", "radar robust", "TE front (paper)", "TE front (general)", "TE back (loose)",
                          "TE back (tight)", "IMU + radar + events"};
constexpr int kNumMethods = 7;

// The synthetic twins of the paper's sequences (accuracy and speed share them under OUT/seqs).
struct Twin {
  std::string name, scene, profile;
  std::uint64_t seed;
};
std::vector<Twin> twins() {
  std::vector<Twin> seqs;
  for (int k = 1; k <= 3; ++k) seqs.push_back({"dji" + std::to_string(k), "urban", "dji", static_cast<std::uint64_t>(k)});
  for (int k = 1; k <= 3; ++k) seqs.push_back({"hand" + std::to_string(k), "indoor", "hand", static_cast<std::uint64_t>(k)});
  for (int k = 1; k <= 3; ++k) seqs.push_back({"road" + std::to_string(k), "road", "road", static_cast<std::uint64_t>(k)});
  return seqs;
}
gen::GenOptions twin_options(const Twin& q, double duration) {
  gen::GenOptions g;
  g.scene = q.scene;
  g.profile = q.profile;
  g.seed = q.seed;
  g.duration_ns = twist::s_to_ns(duration);
  g.noise = "realistic";
  g.renderer.hdr = true;  // the scenes' radiance: the paper's dynamic range (dji 62, hand 90, road 100 dB)
  return g;
}
// A stress sequence: room scene, profile p at peak rate w (speed's sequences, OUT/seqs/p_w; the
// stress sweep sets the scene and the rest phases and names them OUT/seqs/scene_p_w).
gen::GenOptions stress_options(const std::string& p, double w, double duration) {
  gen::GenOptions g;
  g.scene = "room";
  g.profile = p;
  g.seed = 1;
  g.duration_ns = twist::s_to_ns(duration);
  g.peak_rate_rad_s = w;
  g.noise = "realistic";
  g.renderer.hdr = true;  // no change in room (no radiance scales); urban, indoor, road: HDR
  return g;
}
std::string stress_name(const std::string& p, double w) {
  std::ostringstream name;
  name << p << "_" << w;
  return name.str();
}

int accuracy(const fs::path& out, double duration, bool tight_coupling, bool quiet) {
  fs::create_directories(out / "seqs");
  const std::vector<Twin> seqs = twins();
  std::map<std::string, std::vector<MethodResult>> table;
  std::ostringstream json;
  json << "{\"machine\": \"" << machine_name() << "\", \"sequences\": {";
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    const auto& q = seqs[i];
    const gen::GenOptions g = twin_options(q, duration);
    const fs::path seq = out / "seqs" / q.name;
    ensure_sequence(g, seq, quiet);
    const auto gt = io::read_groundtruth_csv(seq / "groundtruth.csv");
    std::vector<MethodResult> r(kNumMethods);
    est::EstimatorOptions base;
    base.progress = false;
    base.use_imu = false;  // the paper's methods: radar and events (the IMU has its own column)
    const fs::path est = out / "est" / q.name;
    // Default run without the IMU: radar robust, TE front (general), TE back (loose).
    const auto rep = run(seq, est / "default", base, gt);
    if (rep.front && rep.front->lin) r[1].lin = rep.front->lin->ave;
    if (rep.front && rep.front->ang) r[3].ang = rep.front->ang->ave;
    if (rep.back && rep.back->lin) r[4].lin = rep.back->lin->ave;
    if (rep.back && rep.back->ang) r[4].ang = rep.back->ang->ave;
    eval::write_evaluation_plots(out / "plots" / q.name, seq, est / "default", "twist-bench", std::cerr);
    // Plain least squares on the radar.
    est::EstimatorOptions lsq = base;
    lsq.radar_plain_lsq = true;
    lsq.use_events = false;
    lsq.run_smoother = false;
    const auto rl = run(seq, est / "radar_lsq", lsq, gt);
    if (rl.front && rl.front->lin) r[0].lin = rl.front->lin->ave;
    // The paper's route for the angular front-end.
    est::EstimatorOptions paper = base;
    paper.events.route = est::EventFrontEndOptions::Route::kEpipolar;
    paper.events.patch_size_px = 10;  // one full flow per patch: the paper's small patches
    paper.run_smoother = false;
    const auto rp = run(seq, est / "front_paper", paper, gt);
    if (rp.front && rp.front->ang) r[2].ang = rp.front->ang->ave;
    // Tightly coupled back-end (slow on long sequences: one Ceres residual per detection and flow).
    if (tight_coupling) {
      est::EstimatorOptions tight = base;
      tight.smoother.tightly_coupled = true;
      const auto rt = run(seq, est / "back_tight", tight, gt);
      if (rt.back && rt.back->lin) r[5].lin = rt.back->lin->ave;
      if (rt.back && rt.back->ang) r[5].ang = rt.back->ang->ave;
    }
    // The same with the simulated IMU's gyro in the smoother.
    est::EstimatorOptions imu = base;
    imu.use_imu = true;
    const auto ri = run(seq, est / "imu", imu, gt);
    if (ri.back && ri.back->lin) r[6].lin = ri.back->lin->ave;
    if (ri.back && ri.back->ang) r[6].ang = ri.back->ang->ave;
    table[q.name] = r;
    json << (i ? ", " : "") << "\"" << q.name << "\": {";
    for (int m = 0; m < kNumMethods; ++m) {
      json << (m ? ", " : "") << "\"" << kMethods[m] << "\": {\"lin_ave\": " << (std::isfinite(r[m].lin) ? cell(r[m].lin) : "null")
           << ", \"ang_ave\": " << (std::isfinite(r[m].ang) ? cell(r[m].ang) : "null") << "}";
    }
    json << "}";
    if (!quiet) std::cout << "  " << q.name << " done\n";
  }
  json << "}}\n";
  io::write_file_atomic(out / "accuracy.json", json.str());

  std::ostringstream md;
  md << "# twist accuracy on synthetic twins of the paper's sequences\n\n"
     << "Sequences: " << duration << " s each, realistic noise (events, radar, IMU presets), fixed seeds; "
     << "AVE = mean |est - gt| over the ground-truth samples covered. Machine: " << machine_name() << ".\n\n";
  auto write = [&](const char* title, bool lin) {
    md << "## " << title << "\n\n| sequence |";
    std::vector<int> cols;
    for (int m = 0; m < kNumMethods; ++m) {
      const bool has = lin ? (m != 2 && m != 3) : (m >= 2);
      if (!has) continue;
      cols.push_back(m);
      md << " " << kMethods[m] << " |";
    }
    md << "\n|---|";
    for (std::size_t c = 0; c < cols.size(); ++c) md << "---|";
    md << "\n";
    std::vector<double> sum(kNumMethods, 0.0);
    std::vector<int> n(kNumMethods, 0);
    for (const auto& q : seqs) {
      md << "| " << q.name << " |";
      for (int m : cols) {
        const double v = lin ? table[q.name][m].lin : table[q.name][m].ang;
        md << " " << cell(v) << " |";
        if (std::isfinite(v)) sum[m] += v, ++n[m];
      }
      md << "\n";
    }
    md << "| **mean** |";
    for (int m : cols) md << " **" << cell(n[m] ? sum[m] / n[m] : nan()) << "** |";
    md << "\n\n";
  };
  write("Linear velocity AVE (m/s)", true);
  write("Angular velocity AVE (rad/s)", false);
  md << "TE columns: radar and events only (`pipeline: {use_imu: false}`); the last column adds the simulated "
        "IMU's gyroscope (ADIS16448-class noise, bias and walk) to the loose back-end.\n\n"
     << "Plots (estimate against ground truth per axis, error over time, NEES): `plots/<sequence>/` (without the IMU).\n";
  io::write_file_atomic(out / "accuracy.md", md.str());
  std::cout << md.str();
  return 0;
}

// The sweep's options: every scene, every agile profile, each starting and ending at rest.
struct StressOptions {
  std::vector<std::string> scenes = {"room", "urban", "indoor", "road"};  // scenes swept
  std::vector<std::string> profiles = {"flip", "spin", "random", "lissajous"};  // agile profiles
  std::vector<double> rates = {1, 2, 5, 10, 20, 30, 40};  // peak |w_B|, rad/s
  double duration_s = 2.0;  // per sequence
  double rest_s = 0.3;      // still at both ends (then eased in over 0.2 s)
};

// The angular errors of one sequence: three methods, the still phases of the smoother.
struct StressCell {
  double ave[4] = {nan(), nan(), nan(), nan()};  // TE front (general), TE front (paper), TE back, + IMU
  double mean_w = nan();                  // mean |w_gt|
  std::optional<eval::StillStats> still;  // of TE back
  double back_coverage = nan();
};

int stress(const fs::path& out, const StressOptions& so, bool quiet) {
  const char* methods[] = {"TE front (general)", "TE front (paper)", "TE back (loose)", "TE back + IMU"};
  constexpr int kStressMethods = 4;
  std::map<std::string, StressCell> cells;  // key scene/profile/rate
  auto key = [](const std::string& sc, const std::string& p, double w) { return sc + "/" + stress_name(p, w); };
  for (const auto& scene : so.scenes) {
    for (const auto& p : so.profiles) {
      for (double w : so.rates) {
        gen::GenOptions g = stress_options(p, w, so.duration_s);
        g.scene = scene;
        g.rest_s = so.rest_s;
        const std::string name = scene + "_" + stress_name(p, w);
        const fs::path seq = out / "seqs" / name;
        ensure_sequence(g, seq, quiet);
        const auto gt = io::read_groundtruth_csv(seq / "groundtruth.csv");
        StressCell c;
        c.mean_w = gen::motion_stats(gt).ang_mean;
        est::EstimatorOptions base;
        base.progress = false;
        base.use_imu = false;  // radar and events; the gyro has its own row (it clips at 35 rad/s)
        const auto r = run(seq, out / "est" / name / "default", base, gt);
        est::EstimatorOptions imu = base;
        imu.use_imu = true;
        const auto ri = run(seq, out / "est" / name / "imu", imu, gt);
        c.ave[3] = ri.back && ri.back->ang ? ri.back->ang->ave : nan();
        est::EstimatorOptions paper = base;
        paper.events.route = est::EventFrontEndOptions::Route::kEpipolar;
        paper.events.patch_size_px = 10;  // one full flow per patch: the paper's small patches
        paper.run_smoother = false;
        const auto rp = run(seq, out / "est" / name / "paper", paper, gt);
        c.ave[0] = r.front && r.front->ang ? r.front->ang->ave : nan();
        c.ave[1] = rp.front && rp.front->ang ? rp.front->ang->ave : nan();
        c.ave[2] = r.back && r.back->ang ? r.back->ang->ave : nan();
        if (r.back) {
          c.still = r.back->still;
          c.back_coverage = r.back->ang ? r.back->ang->coverage : 0.0;
        }
        cells[key(scene, p, w)] = c;
        if (!quiet) std::cout << "  " << name << " done\n";
      }
    }
  }

  auto rel_cell = [](double ave, double mean_w) {
    const double rel = ave / mean_w;
    return cell(ave) + " (" + (std::isfinite(rel) ? cell(100 * rel) + "%" : std::string("n/a")) + ")";
  };
  std::ostringstream md, json;
  md << "# twist stress sweep: angular AVE (rad/s) and relative error by peak rate\n\n"
     << so.duration_s << " s per sequence, still for " << so.rest_s << " s at both ends, realistic noise. "
     << "Relative error = angular AVE / mean |w_gt| (an estimate that is NaN is not counted: see coverage). "
     << "Still = ground truth |w_B| < 0.05 rad/s. Machine: " << machine_name() << ".\n";
  std::string csv = "scene,profile,method,rate_rad_s,ang_ave_rad_s,rel_error\n";
  json << "{";
  int ci = 0;
  for (const auto& scene : so.scenes) {
    md << "\n## " << scene << "\n\n| profile | method |";
    for (double w : so.rates) md << " " << w << " |";
    md << " breaks at |\n|---|---|";
    for (std::size_t i = 0; i <= so.rates.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& p : so.profiles) {
      for (int m = 0; m < kStressMethods; ++m) {
        md << "| " << p << " | " << methods[m] << " |";
        std::ostringstream last;
        last << "> " << so.rates.back();
        std::string breaks = last.str();
        json << (ci++ ? ", " : "") << "\"" << scene << " / " << p << " / " << methods[m] << "\": {\"rates\": [";
        std::string aves;
        for (std::size_t k = 0; k < so.rates.size(); ++k) {
          const StressCell& c = cells[key(scene, p, so.rates[k])];
          const double rel = c.ave[m] / c.mean_w;
          md << " " << rel_cell(c.ave[m], c.mean_w) << " |";
          if ((!std::isfinite(rel) || rel > 0.10) && breaks[0] == '>') {
            std::ostringstream b;
            b << so.rates[k];
            breaks = b.str();
          }
          json << (k ? ", " : "") << so.rates[k];
          aves += std::string(k ? ", " : "") + (std::isfinite(c.ave[m]) ? cell(c.ave[m]) : "null");
          csv += scene + "," + p + "," + methods[m] + ",";
          io::append_double(csv, so.rates[k]);
          csv += ',';
          io::append_double(csv, c.ave[m]);
          csv += ',';
          io::append_double(csv, rel);
          csv += '\n';
        }
        md << " " << breaks << " |\n";
        json << "], \"ang_ave\": [" << aves << "], \"breaks_at\": \"" << breaks << "\"}";
      }
    }
    // The smoother in the still phases and its coverage: what the AVE above does not show.
    md << "\nTE back (loose), still phases: finite share / AVE (rad/s); whole-sequence angular coverage.\n\n"
       << "| profile |";
    for (double w : so.rates) md << " " << w << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < so.rates.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& p : so.profiles) {
      md << "| " << p << " |";
      for (double w : so.rates) {
        const StressCell& c = cells[key(scene, p, w)];
        if (c.still)
          md << " " << cell(100 * c.still->finite) << "% / " << cell(c.still->ave) << "; cov " << cell(100 * c.back_coverage) << "% |";
        else
          md << " n/a; cov " << cell(100 * c.back_coverage) << "% |";
      }
      md << "\n";
    }
  }
  json << "}\n";

  // The worst case per rate over every scene and profile: the number to move.
  md << "\n## Worst case per rate (over every scene and profile)\n\n"
     << "| rate (rad/s) | TE front (general) | TE back (loose) | TE back + IMU | TE back still: lowest finite share | "
        "TE back still: highest AVE | TE back: lowest coverage |\n|---|---|---|---|---|---|---|\n";
  for (double w : so.rates) {
    double worst[4] = {-1, -1, -1, -1};
    std::string where[4];
    double min_finite = 2, max_still = -1, min_cov = 2;
    std::string wf, ws, wc;
    for (const auto& scene : so.scenes) {
      for (const auto& p : so.profiles) {
        const StressCell& c = cells[key(scene, p, w)];
        const std::string at = scene + " " + p;
        for (int m : {0, 2, 3}) {
          double rel = c.ave[m] / c.mean_w;
          if (!std::isfinite(rel)) rel = std::numeric_limits<double>::infinity();  // nothing estimated: worst
          if (rel > worst[m]) worst[m] = rel, where[m] = at;
        }
        if (c.still && c.still->finite < min_finite) min_finite = c.still->finite, wf = at;
        if (c.still && std::isfinite(c.still->ave) && c.still->ave > max_still) max_still = c.still->ave, ws = at;
        if (std::isfinite(c.back_coverage) && c.back_coverage < min_cov) min_cov = c.back_coverage, wc = at;
      }
    }
    auto pct = [](double r) { return std::isfinite(r) ? cell(100 * r) + "%" : std::string("n/a"); };
    md << "| " << w << " | " << pct(worst[0]) << " (" << where[0] << ") | " << pct(worst[2]) << " (" << where[2] << ") | "
       << pct(worst[3]) << " (" << where[3] << ") | "
       << (wf.empty() ? "n/a" : pct(min_finite) + " (" + wf + ")") << " | "
       << (ws.empty() ? "n/a" : cell(max_still) + " rad/s (" + ws + ")") << " | "
       << (wc.empty() ? "n/a" : pct(min_cov) + " (" + wc + ")") << " |\n";
  }
  md << "\nA method breaks at the first rate where its relative error exceeds 10%. Plot: `stress.svg` / `stress.png` "
        "(from `stress.csv`).\n";
  fs::create_directories(out);
  io::write_file_atomic(out / "stress.md", md.str());
  io::write_file_atomic(out / "stress.json", json.str());
  io::write_file_atomic(out / "stress.csv", csv);
  eval::write_stress_plot(out, out / "stress.csv", "twist-bench", std::cerr);
  std::cout << md.str();
  return 0;
}

double median(std::vector<double> v) {
  if (v.empty()) return nan();
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The estimator's real-time factor (sequence duration / wall time, default options) on every
// twin and on the stress sequences at the sweep's highest rate, with the time of each part: on
// one thread (events.solve_thread false, the one core) and with the event front-end's
// solves on a second thread (the default); the worst sequence of each in the summary lines.
void realtime_table(const fs::path& out, double duration, double stress_rate, bool quiet, std::ostream& md) {
  struct Row {
    std::string name;
    est::EstimatorSummary one, two;
  };
  auto factor = [](const est::EstimatorSummary& s) { return s.sequence_seconds / s.wall_seconds; };
  std::vector<std::pair<std::string, gen::GenOptions>> seqs;
  for (const Twin& q : twins()) seqs.emplace_back(q.name, twin_options(q, duration));
  for (const char* p : {"flip", "spin", "random"}) seqs.emplace_back(stress_name(p, stress_rate), stress_options(p, stress_rate, 1.0));
  std::vector<Row> rows;
  for (const auto& [name, g] : seqs) {
    const fs::path seq = out / "seqs" / name;
    ensure_sequence(g, seq, quiet);
    est::EstimatorOptions o;
    o.progress = false;
    Row r{name, {}, {}};
    o.events.solve_thread = false;
    r.one = est::run_estimator(seq, out / "est" / name / "speed", o);
    o.events.solve_thread = true;
    r.two = est::run_estimator(seq, out / "est" / name / "speed", o);
    rows.push_back(r);
    if (!quiet)
      std::cout << "  " << name << ": " << cell(factor(r.one)) << "x real time on one thread, " << cell(factor(r.two))
                << "x on two\n";
  }
  md << "\n## Real-time factor per sequence\n\nDefault options; twins " << duration << " s, stress sequences 1 s at "
     << stress_rate << " rad/s peak. One thread: `events.solve_thread: false`; two: the event front-end's solves on a "
     << "second thread (the default; the same estimates).\n\n"
     << "| sequence | events | wall (s), 1 thread | real-time factor, 1 thread | events (s) | smoother (s) | radar (s) "
        "| wall (s), 2 threads | real-time factor, 2 threads |\n|---|---|---|---|---|---|---|---|---|\n";
  const Row *worst1 = nullptr, *worst2 = nullptr;
  for (const Row& r : rows) {
    if (!worst1 || factor(r.one) < factor(worst1->one)) worst1 = &r;
    if (!worst2 || factor(r.two) < factor(worst2->two)) worst2 = &r;
    md << "| " << r.name << " | " << r.one.events << " | " << cell(r.one.wall_seconds) << " | " << cell(factor(r.one))
       << "x | " << cell(r.one.events_seconds) << " | " << cell(r.one.smoother_seconds) << " | " << cell(r.one.radar_seconds)
       << " | " << cell(r.two.wall_seconds) << " | " << cell(factor(r.two)) << "x |\n";
  }
  if (worst1)
    md << "\nWorst: " << worst1->name << " at " << cell(factor(worst1->one)) << "x real time on one thread, "
       << worst2->name << " at " << cell(factor(worst2->two)) << "x on two.\n";
}

int speed(const fs::path& out, int repeats, bool sequences, double duration, double stress_rate, bool quiet) {
  std::vector<double> fps, rays, radar_us, ev_rate, upd_ms, rtf, gen_rtf;
  for (int k = 0; k < repeats; ++k) {
    gen::GenOptions g;
    g.scene = "room";
    g.profile = "lissajous";
    g.seed = 1;
    g.duration_ns = 1'000'000'000;
    g.noise = "realistic";
    const fs::path seq = out / "seqs" / ("speed" + std::to_string(k));
    fs::remove_all(seq);
    const auto s = gen::generate_sequence(g, seq);
    fps.push_back(s.frames / s.render_s);
    const auto ro = sim::RadarSimOptions::realistic();
    rays.push_back(static_cast<double>(ro.rays) * s.scans / std::max(s.radar_s, 1e-9));
    gen_rtf.push_back(g.duration_ns / 1e9 / s.wall_s);
    est::EstimatorOptions o;
    o.progress = false;
    const auto e = est::run_estimator(seq, out / "est" / ("speed" + std::to_string(k)), o);
    radar_us.push_back(1e6 * e.radar_seconds / std::max<std::size_t>(e.scans, 1));
    ev_rate.push_back(e.events / std::max(e.events_seconds, 1e-9));
    upd_ms.push_back(e.smoother.updates ? 1e3 * e.smoother.update_seconds_total / e.smoother.updates : nan());
    rtf.push_back(e.sequence_seconds / e.wall_seconds);
    if (!quiet) std::cout << "  repeat " << k + 1 << "/" << repeats << " done\n";
  }
  std::ostringstream md;
  md << "# twist speed (medians over " << repeats << " repeats)\n\nMachine: " << machine_name()
     << ". Sequence: room, lissajous (5 rad/s peak), 1 s, realistic noise.\n\n| quantity | median |\n|---|---|\n"
     << "| radar front-end, time per scan | " << cell(median(radar_us)) << " us |\n"
     << "| event front-end throughput | " << cell(median(ev_rate) / 1e6) << " M events/s |\n"
     << "| back-end, time per update | " << cell(median(upd_ms)) << " ms |\n"
     << "| estimator real-time factor (default options: two threads) | " << cell(median(rtf)) << "x |\n"
     << "| simulator: frames rendered per second (render + read back) | " << cell(median(fps)) << " |\n"
     << "| simulator: radar rays per second | " << cell(median(rays) / 1e6) << " M |\n"
     << "| simulator: real-time factor of twist-gen | " << cell(median(gen_rtf)) << "x |\n";
  if (sequences) realtime_table(out, duration, stress_rate, quiet, md);
  fs::create_directories(out);
  std::ofstream(out / "speed.md") << md.str();
  std::cout << md.str();
  return 0;
}

// Ground truth at t by linear interpolation (slerp for the attitude).
GroundTruthSample gt_at(const std::vector<GroundTruthSample>& gt, TimeNs t) {
  auto it = std::lower_bound(gt.begin(), gt.end(), t,
                             [](const GroundTruthSample& g, TimeNs x) { return g.t < x; });
  if (it == gt.begin()) return gt.front();
  if (it == gt.end()) return gt.back();
  const GroundTruthSample& a = *(it - 1);
  const GroundTruthSample& b = *it;
  const double u = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  GroundTruthSample g;
  g.t = t;
  g.T_W_B.q = a.T_W_B.q.slerp(u, b.T_W_B.q);
  g.T_W_B.t = (1 - u) * a.T_W_B.t + u * b.T_W_B.t;
  g.v_B = (1 - u) * a.v_B + u * b.v_B;
  g.w_B = (1 - u) * a.w_B + u * b.w_B;
  return g;
}

// The front-end's flows against the truth: it runs with the true v_B as its radar, and every
// flow of every solve gets the true motion field at its pixel and time. The depth is a ray cast
// (mj_ray on the scene's static geometry) from the true camera pose along the flow's ray, so
//   x_dot = rho A(x) v_C + B(x) w_C,  rho = 1 / z,  and the relative error is |g^T x_dot - 1|
// (g^T x_dot = 1 for a perfect normal flow). What found the scenes' z-fighting: there the median
// was 1.0, now it is about 0.05. Moving (mocap) bodies are cast where the scene file puts them.
int flowcheck(const fs::path& seq, const std::string& scene_dir, double seconds, const std::string& json_path) {
  const auto info = io::read_sequence_info(seq / "sequence.yaml");
  if (!info.camera) throw InputError((seq / "sequence.yaml").string(), "camera", "the sequence has no camera");
  const fs::path scene = fs::path(scene_dir) / (info.scene + ".xml");
  char err[1000] = "";
  mjModel* m = mj_loadXML(scene.string().c_str(), nullptr, err, sizeof err);
  if (!m) throw InputError(scene.string(), "", std::string("MuJoCo cannot load it: ") + err);
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  const auto gt = io::read_groundtruth_csv(seq / "groundtruth.csv");
  const CameraCalibration& cam = *info.camera;
  const Mat3 R_BC = cam.T_B_S.R();
  const Vec3 t_BC = cam.T_B_S.t;
  est::EventFrontEnd fe(cam, est::EventFrontEndOptions{});
  io::EventReader reader(seq / "events.h5", cam.width, cam.height);
  std::vector<Event> chunk;
  std::vector<double> rel;
  double ang_err = 0;
  int solves = 0;
  const TimeNs t_end = s_to_ns(seconds);
  bool done = false;
  while (!done && reader.read(chunk, 1 << 16)) {
    for (std::size_t i = 0; i < chunk.size() && !done; i += 2000) {
      const std::size_t n = std::min<std::size_t>(2000, chunk.size() - i);
      if (chunk[i].t > t_end) {
        done = true;
        break;
      }
      fe.set_linear_velocity(chunk[i].t + cam.time_offset_ns, gt_at(gt, chunk[i].t + cam.time_offset_ns).v_B);
      fe.add_events(chunk.data() + i, n);
      const auto est = fe.take_estimates();
      if (est.empty()) continue;
      ++solves;
      ang_err += (est.back().value - gt_at(gt, est.back().t).w_B).norm();
      for (const auto& f : fe.last_flows()) {
        const GroundTruthSample g = gt_at(gt, f.t + cam.time_offset_ns);
        const Mat3 R_WC = g.T_W_B.R() * R_BC;
        const Vec3 p = g.T_W_B * t_BC, dir = R_WC * Vec3(f.x.x(), f.x.y(), 1.0);
        const mjtNum pnt[3] = {p.x(), p.y(), p.z()}, vec[3] = {dir.x(), dir.y(), dir.z()};
        int geom = -1;
        const double z = mj_ray(m, d, pnt, vec, nullptr, 1, -1, &geom);  // along (x, y, 1): z
        const double rho = z > 0 ? 1.0 / z : 0.0;
        const Vec3 w_C = R_BC.transpose() * g.w_B, v_C = sensor_velocity(R_BC, t_BC, g.v_B, g.w_B);
        const Vec2 xdot = rho * motion_A(f.x) * v_C + motion_B(f.x) * w_C;
        rel.push_back(std::abs(f.g.dot(xdot) - 1.0));
      }
    }
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  if (rel.empty()) throw InputError(seq.string(), "", "the front-end solved no slice in the first " + std::to_string(seconds) + " s");
  std::sort(rel.begin(), rel.end());
  auto q = [&](double f) { return rel[std::min(rel.size() - 1, static_cast<std::size_t>(f * rel.size()))]; };
  const double within = static_cast<double>(std::lower_bound(rel.begin(), rel.end(), 0.1) - rel.begin()) / rel.size();
  std::cout << "flowcheck " << seq.string() << ": " << rel.size() << " flows of " << solves
            << " solves; relative normal-speed error median " << q(0.5) << ", p75 " << q(0.75) << ", p90 "
            << q(0.9) << ", within 10%: " << 100 * within << "%; front-end angular error (true v) "
            << ang_err / solves << " rad/s\n";
  if (!json_path.empty()) {
    std::ofstream(json_path) << "{\"flows\": " << rel.size() << ", \"solves\": " << solves << ", \"median\": " << q(0.5)
                             << ", \"p75\": " << q(0.75) << ", \"p90\": " << q(0.9) << ", \"within_10\": " << within
                             << ", \"angular_error\": " << ang_err / solves << "}\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"twist-bench: accuracy tables, the angular-rate stress sweep, speed and the flow check"};
  app.require_subcommand(1);
  std::string out = "out/bench";
  double duration = 10.0;
  int repeats = 3;
  bool quiet = false, no_tight = false;
  StressOptions so;
  auto* acc = app.add_subcommand("accuracy", "nine synthetic twins (dji1-3, hand1-3, road1-3), six methods");
  acc->add_option("--out", out, "output folder (sequences are generated once and reused)")->capture_default_str();
  acc->add_option("--duration", duration, "seconds per sequence")->capture_default_str();
  acc->add_flag("--no-tight", no_tight, "skip the tightly coupled back-end (the slowest method)");
  auto* st = app.add_subcommand("stress", "every scene and agile profile at rising peak rates, still at both ends");
  st->add_option("--out", out, "output folder")->capture_default_str();
  st->add_option("--duration", so.duration_s, "seconds per sequence")->capture_default_str();
  st->add_option("--rest", so.rest_s, "seconds still at both ends of each sequence")->capture_default_str();
  st->add_option("--rates", so.rates, "peak rates (rad/s)")->capture_default_str();
  st->add_option("--scenes", so.scenes, "scenes swept")->capture_default_str();
  st->add_option("--profiles", so.profiles, "agile profiles swept")->capture_default_str();
  auto* sp = app.add_subcommand("speed", "time of every part");
  sp->add_option("--out", out, "output folder")->capture_default_str();
  sp->add_option("--repeats", repeats, "repeats (median)")->capture_default_str();
  bool no_sequences = false;
  double speed_duration = 10.0, speed_rate = 40.0;
  sp->add_flag("--no-sequences", no_sequences, "skip the real-time factor on the twins and stress sequences");
  sp->add_option("--duration", speed_duration, "seconds per twin (shared with accuracy's under OUT/seqs)")->capture_default_str();
  sp->add_option("--stress-rate", speed_rate, "peak rate of the stress sequences (rad/s)")->capture_default_str();
  std::string fc_seq, fc_scenes = sim::kDefaultSceneDir, fc_json;
  double fc_seconds = 1.0;
  auto* fc = app.add_subcommand("flowcheck", "the event front-end's normal flows against the scene's true motion field");
  fc->add_option("--seq", fc_seq, "simulated sequence folder")->required();
  fc->add_option("--scene-dir", fc_scenes, "folder of the MJCF scenes")->capture_default_str();
  fc->add_option("--seconds", fc_seconds, "check the first seconds")->capture_default_str();
  fc->add_option("--json", fc_json, "also write the statistics as JSON");
  app.add_flag("-q,--quiet", quiet, "less output");
  CLI11_PARSE(app, argc, argv);
  try {
    if (*acc) return accuracy(out, duration, !no_tight, quiet);
    if (*st) return stress(out, so, quiet);
    if (*sp) return speed(out, repeats, !no_sequences, speed_duration, speed_rate, quiet);
    if (*fc) return flowcheck(fc_seq, fc_scenes, fc_seconds, fc_json);
  } catch (const std::exception& e) {
    std::cerr << "twist-bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
