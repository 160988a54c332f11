// Writes the events.h5 seeds of the fuzz corpus (binary, so made at build time rather than
// kept in the repository): make_events_h5_seed DIR.
#include <filesystem>
#include <vector>

#include "h5_builder.h"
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
  // The public datasets' layouts (t in us): DSEC with t_offset and ms_to_idx, M3ED's two cameras.
  std::vector<std::uint32_t> t;
  std::vector<std::int64_t> t64;
  std::vector<std::uint16_t> x, y;
  std::vector<std::uint8_t> p;
  std::vector<std::int8_t> p8;
  for (int i = 0; i < 20; ++i) {
    t.push_back(static_cast<std::uint32_t>(300 * i));
    t64.push_back(300 * i);
    x.push_back(static_cast<std::uint16_t>(i % 346));
    y.push_back(static_cast<std::uint16_t>((7 * i) % 260));
    p.push_back(static_cast<std::uint8_t>(i % 2));
    p8.push_back(static_cast<std::int8_t>(i % 2));
  }
  twist::test::H5Builder(dir / "seed_dsec.h5")
      .put("/events/t", t).put("/events/x", x).put("/events/y", y).put("/events/p", p)
      .scalar("/t_offset", std::int64_t{1000}).put("/ms_to_idx", twist::test::ms_index(t));
  twist::test::H5Builder(dir / "seed_m3ed.h5")
      .put("/prophesee/left/t", t64).put("/prophesee/left/x", x).put("/prophesee/left/y", y).put("/prophesee/left/p", p8)
      .put("/prophesee/left/ms_map_idx", twist::test::ms_index(t64));
  return 0;
}
