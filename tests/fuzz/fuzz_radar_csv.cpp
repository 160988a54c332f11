// radar.csv (DESIGN 4) for a 3-D and a 2-D radar.
#include <cmath>

#include "fuzz_target.h"
#include "twist/io/sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<twist::RadarCalibration> radars = [] {
    std::vector<twist::RadarCalibration> r(2);
    r[0].name = "front";
    r[1].name = "side";
    r[1].dims = 2;
    return r;
  }();
  return twist::fuzz::on_file(data, size, "radar.csv", [](const auto& f) {
    for (const auto& s : twist::io::read_radar_csv(f, radars)) {
      if (s.radar < 0 || s.radar >= 2) twist::fuzz::contract("radar index outside the calibration");
      if (s.points.size() != s.doppler.size()) twist::fuzz::contract("points and Doppler differ in count");
    }
  });
}
