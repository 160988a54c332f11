// One scan file of the nuScenes radar layout (io::read_nuscenes), in an otherwise valid folder.
#include <cmath>
#include <fstream>

#include "fuzz_target.h"
#include "twist/io/nuscenes.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir = [] {
    const auto d = twist::fuzz::scratch() / "nuscenes";
    std::filesystem::create_directories(d / "radar" / "front");
    std::ofstream(d / "radar" / "front_calib_extrinsic.csv") << "Tx,Ty,Tz,q1,q2,q3,q4\n3.4,0,0.5,1,0,0,0\n";
    std::ofstream(d / "radar" / "front" / "time_stamps_sec.csv") << "timestamp_sec\n0.1\n";
    return d;
  }();
  return twist::fuzz::on_file(data, size, "nuscenes/radar/front/1.csv", [](const auto&) {
    const auto rec = twist::io::read_nuscenes(dir);
    for (const auto& s : rec.scans) {
      if (s.points.empty()) twist::fuzz::contract("an empty scan was kept");
      if (s.points.size() != s.doppler.size()) twist::fuzz::contract("points and Doppler differ in count");
      for (std::size_t i = 0; i < s.size(); ++i)
        if (!s.points[i].allFinite() || !std::isfinite(s.doppler[i]) || s.points[i].z() != 0.0)
          twist::fuzz::contract("a detection is not finite, or not in the radar's plane");
    }
  });
}
