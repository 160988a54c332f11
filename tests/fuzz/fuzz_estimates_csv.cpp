// The estimate files twist-eval reads: twist.csv and the front-ends' vector estimates.
#include "fuzz_target.h"
#include "twist/io/sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  twist::fuzz::on_file(data, size, "twist.csv", [](const auto& f) { twist::io::read_twist_csv(f); });
  return twist::fuzz::on_file(data, size, "linear.csv", [](const auto& f) {
    for (const auto& e : twist::io::read_vector_estimates(f))
      for (int i = 0; i < 3; ++i)
        if (e.cov(i, i) < 0) twist::fuzz::contract("negative variance accepted");
  });
}
