// groundtruth.csv (DESIGN 4).
#include <cmath>

#include "fuzz_target.h"
#include "twist/io/sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return twist::fuzz::on_file(data, size, "groundtruth.csv", [](const auto& f) {
    const auto gt = twist::io::read_groundtruth_csv(f);
    for (std::size_t i = 1; i < gt.size(); ++i)
      if (gt[i].t <= gt[i - 1].t) twist::fuzz::contract("unsorted ground truth accepted");
    for (const auto& g : gt)
      if (std::abs(g.T_W_B.q.norm() - 1.0) > 1e-6) twist::fuzz::contract("non-unit quaternion accepted");
  });
}
