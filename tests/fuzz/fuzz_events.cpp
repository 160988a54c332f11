// events.txt through the chunked EventReader (small chunks, so that chunk boundaries are
// crossed), for a 346 x 260 sensor.
#include "fuzz_events.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return twist::fuzz::on_file(data, size, "events.txt", twist::fuzz::read_events);
}
