#include "twist/est/pipeline.h"

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>

#include "twist/error.h"
#include "twist/io/events.h"

namespace twist::est {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

class Progress {
 public:
  Progress(bool on, TimeNs t0, TimeNs t1) : on_(on && t1 - t0 > 2 * kNsPerS), t0_(t0), t1_(t1) {}
  void show(TimeNs t) {
    if (!on_) return;
    const int pct = static_cast<int>(100.0 * static_cast<double>(t - t0_) / std::max<TimeNs>(1, t1_ - t0_));
    if (pct == last_) return;
    last_ = pct;
    const int bar = std::clamp(pct / 4, 0, 25);
    std::cerr << "\r[" << std::string(bar, '#') << std::string(25 - bar, ' ') << "] " << std::setw(3) << pct << "%"
              << std::flush;
  }
  void done() {
    if (on_ && last_ >= 0) std::cerr << "\r" << std::string(40, ' ') << "\r";
  }

 private:
  bool on_;
  TimeNs t0_, t1_;
  int last_ = -1;
};

}  // namespace

EstimatorOptions EstimatorOptions::from_yaml_file(const fs::path& file) {
  if (!fs::exists(file)) throw InputError(file.string(), "", "file does not exist");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::ParserException& e) {
    throw InputError(file.string(), e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
  EstimatorOptions o;
  if (!root || root.IsNull()) return o;
  if (!root.IsMap()) throw InputError(file.string(), 1, "expected a YAML map");
  try {
    for (auto it = root.begin(); it != root.end(); ++it) {
      const std::string key = it->first.as<std::string>();
      const YAML::Node n = it->second;
      if (key == "radar") {
        o.radar = RadarEgoOptions::from_yaml(n);
      } else if (key == "events") {
        o.events = EventFrontEndOptions::from_yaml(n);
      } else if (key == "smoother") {
        o.smoother = SmootherOptions::from_yaml(n);
        if (!n["loss"]) o.smoother.loss = robust_smoother().loss;
      } else if (key == "pipeline") {
        for (auto p = n.begin(); p != n.end(); ++p) {
          const std::string k = p->first.as<std::string>();
          if (k == "use_radar") o.use_radar = p->second.as<bool>();
          else if (k == "use_events") o.use_events = p->second.as<bool>();
          else if (k == "run_smoother") o.run_smoother = p->second.as<bool>();
          else if (k == "radar_plain_lsq") o.radar_plain_lsq = p->second.as<bool>();
          else if (k == "min_doppler_sigma") o.min_doppler_sigma = p->second.as<double>();
          else if (k == "event_chunk") o.event_chunk = p->second.as<std::size_t>();
          else if (k == "seed") o.seed = p->second.as<std::uint64_t>();
          else if (k == "progress") o.progress = p->second.as<bool>();
          else throw InputError(file.string(), p->first.Mark().line + 1, "unknown key 'pipeline." + k + "'");
        }
      } else {
        throw InputError(file.string(), it->first.Mark().line + 1,
                         "unknown section '" + key + "' (pipeline, radar, events, smoother)");
      }
    }
  } catch (const InputError& e) {
    if (e.file() == file.string()) throw;
    throw InputError(file.string(), "", e.what());  // an options parser's own message, with the file
  } catch (const YAML::Exception& e) {
    throw InputError(file.string(), e.mark.line + 1, std::string("bad value: ") + e.msg);
  }
  if (o.event_chunk == 0) throw InputError(file.string(), "", "pipeline.event_chunk must be positive");
  return o;
}

void EstimatorOptions::print(std::ostream& os) const {
  os << "pipeline:\n  use_radar: " << (use_radar ? "true" : "false") << "\n  use_events: " << (use_events ? "true" : "false")
     << "\n  run_smoother: " << (run_smoother ? "true" : "false")
     << "\n  radar_plain_lsq: " << (radar_plain_lsq ? "true" : "false") << "\n  min_doppler_sigma: " << min_doppler_sigma
     << "\n  event_chunk: " << event_chunk
     << "\n  seed: " << seed << "\n";
  os << "radar:\n";
  std::ostringstream r;
  radar.print(r);
  std::istringstream rl(r.str());
  for (std::string line; std::getline(rl, line);) os << "  " << line << "\n";
  os << "events:\n";
  events.print(os, 2);
  os << "smoother:\n";
  std::ostringstream s;
  smoother.print(s);
  std::istringstream sl(s.str());
  for (std::string line; std::getline(sl, line);) os << "  " << line << "\n";
}

void EstimatorSummary::print(std::ostream& os) const {
  os << "summary:\n";
  os << "  radar scans: " << scans << " (" << scans_ok << " used, " << scans - scans_ok << " refused"
     << (last_scan_refusal.empty() ? "" : "; last refusal: " + last_scan_refusal) << ")\n";
  os << "  events: " << events << " -> " << angular_estimates << " angular estimates\n";
  if (imu_samples) os << "  imu: " << imu_samples << " samples (validated, not fused)\n";
  os << "  twist samples: " << twist_samples << "\n";
  if (smoother.updates) {
    os << "  smoother: " << smoother.updates << " updates, mean " << std::setprecision(3)
       << 1e3 * smoother.update_seconds_total / smoother.updates << " ms, max " << 1e3 * smoother.update_seconds_max
       << " ms; measurements " << smoother.radar_velocities << " radar + " << smoother.angular_velocities
       << " angular used, " << smoother.rejected_old + smoother.rejected_invalid << " rejected\n";
  }
  os << "  time: radar " << std::setprecision(3) << radar_seconds << " s, events " << events_seconds << " s, smoother "
     << smoother_seconds << " s, wall " << wall_seconds << " s";
  if (wall_seconds > 0) os << " (" << std::setprecision(3) << sequence_seconds / wall_seconds << "x real time)";
  os << "\n";
}

namespace {

// The body-clock merge of the sequence's streams, as the Pipeline contract asks: the events
// before each scan, then the scan (a scan goes before the events of its own instant).
void feed_sequence(Pipeline& pipe, const std::vector<RadarScan>& scans, std::optional<io::EventReader>& events,
                   const SequenceInfo& info, const EstimatorOptions& opt, Progress& progress) {
  const TimeNs cam_offset = info.camera ? info.camera->time_offset_ns : 0;
  std::vector<Event> buf;
  std::size_t buf_pos = 0;
  bool events_done = !events;
  std::size_t next_scan = 0;
  while (true) {
    if (!events_done && buf_pos == buf.size()) {
      buf_pos = 0;
      if (!events->read(buf, opt.event_chunk)) {
        events_done = true;
        buf.clear();
      }
    }
    const bool have_event = !events_done && buf_pos < buf.size();
    const bool have_scan = next_scan < scans.size();
    if (!have_event && !have_scan) break;
    const TimeNs scan_t = have_scan ? scans[next_scan].t + info.radars[scans[next_scan].radar].time_offset_ns : INT64_MAX;
    if (have_event && buf[buf_pos].t + cam_offset < scan_t) {
      std::size_t end = buf_pos;
      while (end < buf.size() && buf[end].t + cam_offset < scan_t) ++end;
      pipe.feed_events(buf.data() + buf_pos, end - buf_pos);
      buf_pos = end;
      progress.show(buf[end - 1].t + cam_offset);
      continue;
    }
    pipe.feed_scan(scans[next_scan]);
    ++next_scan;
    progress.show(scan_t);
  }
  pipe.finish();
}

}  // namespace

EstimatorSummary run_estimator(const fs::path& sequence_dir, const fs::path& out_dir, const EstimatorOptions& opt,
                               std::ostream* log) {
  const auto wall0 = Clock::now();
  const io::SequencePaths paths = io::find_sequence(sequence_dir);
  const SequenceInfo info = io::read_sequence_info(paths.yaml);

  // --- inputs ---
  std::vector<RadarScan> scans;
  if (opt.use_radar && !paths.radar.empty()) {
    if (info.radars.empty()) throw InputError(paths.yaml.string(), "", "radar.csv exists but sequence.yaml defines no radars");
    scans = io::read_radar_csv(paths.radar, info.radars);
  }
  std::optional<io::EventReader> events;
  if (opt.use_events && !paths.events.empty()) {
    if (!info.camera) throw InputError(paths.yaml.string(), "", "an event file exists but sequence.yaml has no camera");
    events.emplace(paths.events, info.camera->width, info.camera->height);
  }
  if (scans.empty() && !events) {
    throw InputError(paths.dir.string(), "", "nothing to estimate from: no radar.csv and no events (or both disabled)");
  }
  EstimatorOptions run = opt;
  run.use_events = events.has_value();  // no event front-end without events (the camera's offset still counts)
  Pipeline pipe(info.camera, info.radars, run);
  Progress progress(opt.progress && log, 0, std::max<TimeNs>(info.duration_ns, 1));
  feed_sequence(pipe, scans, events, info, opt, progress);
  progress.done();
  const std::vector<VectorEstimate> front_lin = pipe.take_linear(), front_ang = pipe.take_angular();
  const std::vector<TwistSample> twist = pipe.take_twist();

  // --- outputs: only complete files, only what the sequence can give ---
  fs::create_directories(out_dir);
  if (!scans.empty()) io::write_vector_estimates(out_dir / "front_linear.csv", front_lin);
  if (events) io::write_vector_estimates(out_dir / "front_angular.csv", front_ang);
  if (pipe.runs_smoother() && !twist.empty()) {
    io::write_twist_csv(out_dir / "twist.csv", twist);
    io::write_tum(out_dir / "trajectory_tum.txt", integrate_twist(twist));
  }
  EstimatorSummary sum = pipe.summary();
  sum.wall_seconds = since(wall0);
  sum.sequence_seconds = ns_to_s(info.duration_ns);
  return sum;
}

}  // namespace twist::est
