// sequence.yaml (DESIGN 4) through io::read_sequence_info.
#include "fuzz_target.h"
#include "twist/io/sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return twist::fuzz::on_file(data, size, "sequence.yaml", [](const auto& f) {
    const twist::SequenceInfo info = twist::io::read_sequence_info(f);
    if (info.duration_ns < 0) twist::fuzz::contract("negative duration accepted");
    if (info.camera && (info.camera->width < 1 || !(info.camera->fx > 0))) twist::fuzz::contract("bad camera accepted");
  });
}
