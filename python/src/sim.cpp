// twist.generate: twist-gen's job (TWIST_BUILD_SIM).
#include <pybind11/pybind11.h>

#include <cmath>

#include "convert.h"
#include "twist/gen/sequence_gen.h"
#include "twist/io/options.h"

namespace twist::py {

void bind_sim(pyb::module_& m) {
  m.def(
      "generate",
      [](const std::string& scene, const std::string& profile, double duration, std::uint64_t seed, const std::string& noise,
         const pyb::handle& peak_rate, const std::string& out, const std::string& scene_dir) {
        gen::GenOptions o;
        o.scene = scene;
        o.profile = profile;
        if (!(std::isfinite(duration) && duration > 0 && duration < kMaxTimeSeconds))
          throw pyb::value_error("generate: duration must be > 0 seconds, got " + io::number_text(duration));
        o.duration_ns = s_to_ns(duration);
        o.seed = seed;
        o.noise = noise;
        o.scene_dir = scene_dir;
        if (!peak_rate.is_none()) o.peak_rate_rad_s = peak_rate.cast<double>();
        gen::GenSummary s;
        {
          pyb::gil_scoped_release release;
          s = gen::generate_sequence(o, out);
        }
        pyb::dict d;
        d["frames"] = s.frames, d["events"] = s.events, d["scans"] = s.scans, d["detections"] = s.detections;
        d["gt_samples"] = s.gt_samples, d["imu_samples"] = s.imu_samples, d["wall_s"] = s.wall_s, d["peak_rate"] = s.peak_rate;
        return d;
      },
      pyb::arg("scene"), pyb::arg("profile"), pyb::arg("duration"), pyb::arg("seed"), pyb::arg("noise"),
      pyb::arg("peak_rate"), pyb::arg("out"), pyb::arg("scene_dir") = "",
      "twist-gen: writes a synthetic sequence folder `out`; returns generate_sequence's counts.");
}

}  // namespace twist::py
