// imu.csv (DESIGN 4).
#include "fuzz_target.h"
#include "twist/io/sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return twist::fuzz::on_file(data, size, "imu.csv", [](const auto& f) {
    const auto imu = twist::io::read_imu_csv(f);
    for (std::size_t i = 1; i < imu.size(); ++i)
      if (imu[i].t <= imu[i - 1].t) twist::fuzz::contract("unsorted IMU accepted");
    for (const auto& m : imu)
      if (!m.gyro.allFinite() || !m.acc.allFinite()) twist::fuzz::contract("non-finite IMU sample accepted");
  });
}
