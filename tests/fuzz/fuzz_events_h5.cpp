// events.h5 through the chunked EventReader: libhdf5 parses the container, our reader checks
// the datasets (names, types, ranks, lengths) and every event. Seeds: make_events_h5_seed.
#include "fuzz_events.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return twist::fuzz::on_file(data, size, "events.h5", twist::fuzz::read_events);
}
