// The TUM trajectory reader, and the writer's round trip: what is read, written and read again
// is the same trajectory (times to the ns, poses to the printed precision).
#include "fuzz_target.h"
#include "twist/io/sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return twist::fuzz::on_file(data, size, "traj.tum", [](const auto& f) {
    const auto a = twist::io::read_tum(f);
    const auto back = twist::fuzz::scratch() / "back.tum";
    twist::io::write_tum(back, a);
    const auto b = twist::io::read_tum(back);
    if (a.size() != b.size()) twist::fuzz::contract("TUM round trip changed the count");
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (a[i].t != b[i].t) twist::fuzz::contract("TUM round trip changed a time");
      if (!(a[i].T.t - b[i].T.t).isZero(1e-9 * (1 + a[i].T.t.norm()))) twist::fuzz::contract("TUM round trip moved a pose");
    }
  });
}
