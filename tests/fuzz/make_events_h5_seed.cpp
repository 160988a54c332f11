// Writes the events.h5 seeds of the fuzz corpus (binary, so made at build time rather than
// kept in the repository): make_events_h5_seed DIR.
#include <filesystem>
#include <vector>

#include "twist/io/events.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  for (int n : {0, 1, 20}) {
    std::vector<twist::Event> ev;
    for (int i = 0; i < n; ++i)
      ev.push_back({1000 * i, static_cast<std::uint16_t>(i % 346), static_cast<std::uint16_t>((7 * i) % 260),
                    static_cast<std::int8_t>(i % 2 ? 1 : -1)});
    twist::io::write_events(dir / ("seed_" + std::to_string(n) + ".h5"), ev);
  }
  return 0;
}
