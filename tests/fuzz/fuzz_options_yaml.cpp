// The estimator's --config file through the options toolkit; an accepted config must print and
// read back to the same text (the --print-config promise).
#include <sstream>

#include "fuzz_target.h"
#include "twist/est/pipeline.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return twist::fuzz::on_file(data, size, "config.yaml", [](const auto& f) {
    const auto o = twist::est::EstimatorOptions::from_yaml_file(f);
    std::ostringstream a;
    o.print(a);
    const auto back_file = twist::fuzz::scratch() / "printed.yaml";
    std::ofstream(back_file) << a.str();
    std::ostringstream b;
    twist::est::EstimatorOptions::from_yaml_file(back_file).print(b);
    if (a.str() != b.str()) twist::fuzz::contract("printed config reads back different");
  });
}
