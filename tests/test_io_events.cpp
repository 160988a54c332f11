// LIBS: twist_io
// LABELS: unit
// Event streams: HDF5 and text round trips, chunked reading of a large file, bad input.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>

#include "test_util.h"
#include "twist/error.h"
#include "twist/io/events.h"

using namespace twist;
namespace fs = std::filesystem;

namespace {

std::vector<Event> random_events(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Event> ev(n);
  TimeNs t = 1000;
  for (auto& e : ev) {
    t += rng() % 3000;  // equal stamps happen on real sensors and must be kept
    e = {t, static_cast<std::uint16_t>(rng() % 346), static_cast<std::uint16_t>(rng() % 260),
         static_cast<std::int8_t>(rng() % 2 ? 1 : -1)};
  }
  return ev;
}

long peak_rss_kb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

template <class F>
void expect_error(F f, const std::string& where, const std::string& words) {
  try {
    f();
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(where), std::string::npos) << msg;
    EXPECT_NE(msg.find(words), std::string::npos) << msg;
  }
}

// Writes an /events group with the given arrays directly through HDF5 (to make bad files).
void write_raw_h5(const fs::path& f, const std::vector<std::int64_t>& t, const std::vector<std::uint16_t>& x,
                  const std::vector<std::uint16_t>& y, const std::vector<std::uint8_t>& p, bool skip_p = false) {
  const hid_t file = H5Fcreate(f.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t g = H5Gcreate2(file, "/events", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  auto put = [&](const char* name, hid_t type, hid_t mem, const void* data, hsize_t n) {
    const hid_t s = H5Screate_simple(1, &n, nullptr);
    const hid_t d = H5Dcreate2(g, name, type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(d);
    H5Sclose(s);
  };
  put("t", H5T_STD_I64LE, H5T_NATIVE_INT64, t.data(), t.size());
  put("x", H5T_STD_U16LE, H5T_NATIVE_UINT16, x.data(), x.size());
  put("y", H5T_STD_U16LE, H5T_NATIVE_UINT16, y.data(), y.size());
  if (!skip_p) put("p", H5T_STD_U8LE, H5T_NATIVE_UINT8, p.data(), p.size());
  H5Gclose(g);
  H5Fclose(file);
}

}  // namespace

TEST(IoEvents, Hdf5RoundTripAcrossChunkBoundaries) {
  const auto f = test::temp_dir("ev_h5") / "events.h5";
  const auto ev = random_events(300001, 1);
  {
    io::EventWriter w(f);
    for (std::size_t i = 0; i < ev.size(); i += 77777) w.write(ev.data() + i, std::min<std::size_t>(77777, ev.size() - i));
    EXPECT_FALSE(fs::exists(f));  // only the partial file exists until close()
    w.close();
  }
  io::EventReader r(f, 346, 260);
  EXPECT_EQ(r.size(), 300001);
  std::vector<Event> chunk;
  std::size_t k = 0;
  while (r.read(chunk, 65536)) {
    for (const auto& e : chunk) {
      ASSERT_LT(k, ev.size());
      ASSERT_EQ(e.t, ev[k].t);
      ASSERT_EQ(e.x, ev[k].x);
      ASSERT_EQ(e.y, ev[k].y);
      ASSERT_EQ(e.p, ev[k].p);
      ++k;
    }
  }
  EXPECT_EQ(k, ev.size());
  // Small reads: the reader reopens the file every 256 reads (to bound libhdf5's memory) and
  // must go on exactly where it was.
  io::EventReader small(f, 346, 260);
  k = 0;
  int reads = 0;
  while (small.read(chunk, 999)) {
    ++reads;
    for (const auto& e : chunk) {
      ASSERT_EQ(e.t, ev[k].t);
      ASSERT_EQ(e.x, ev[k].x);
      ++k;
    }
  }
  EXPECT_GT(reads, 256);
  EXPECT_EQ(k, ev.size());
}

TEST(IoEvents, TextRoundTripNanosecondExact) {
  const auto f = test::temp_dir("ev_txt") / "events.txt";
  const auto ev = random_events(10000, 2);
  io::write_events(f, ev);
  const auto back = io::read_all_events(f, 346, 260);
  ASSERT_EQ(back.size(), ev.size());
  for (std::size_t i = 0; i < ev.size(); ++i) {
    ASSERT_EQ(back[i].t, ev[i].t);
    ASSERT_EQ(back[i].x, ev[i].x);
    ASSERT_EQ(back[i].p, ev[i].p);
  }
}

TEST(IoEvents, EcdTextFormat) {
  const auto f = test::temp_dir("ev_ecd") / "events.txt";
  std::ofstream(f) << "17.276289 120 33 1\n17.276290 4 179 0\n";
  const auto ev = io::read_all_events(f, 240, 180);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].t, 17276289000);
  EXPECT_EQ(ev[1].t, 17276290000);
  EXPECT_EQ(ev[0].p, 1);
  EXPECT_EQ(ev[1].p, -1);
  EXPECT_EQ(ev[1].y, 179);
}

// 10 million events written and read back in chunks: the reader's memory is one chunk.
TEST(IoEvents, TenMillionEventsInChunks) {
  const auto f = test::temp_dir("ev_big") / "events.h5";
  constexpr std::size_t kTotal = 10000000, kChunk = 1 << 18;
  const long rss_before = peak_rss_kb();
  std::mt19937_64 rng(3);
  TimeNs t = 0;
  std::uint64_t sum_w = 0;
  {
    io::EventWriter w(f);
    std::vector<Event> chunk(kChunk);
    for (std::size_t done = 0; done < kTotal;) {
      const std::size_t n = std::min(kChunk, kTotal - done);
      for (std::size_t i = 0; i < n; ++i) {
        t += 1 + rng() % 100;
        chunk[i] = {t, static_cast<std::uint16_t>(rng() % 346), static_cast<std::uint16_t>(rng() % 260),
                    static_cast<std::int8_t>((rng() & 1) ? 1 : -1)};
        sum_w += chunk[i].x + 7 * chunk[i].y + (chunk[i].p > 0);
      }
      w.write(chunk.data(), n);
      done += n;
    }
    w.close();
  }
  io::EventReader r(f, 346, 260);
  ASSERT_EQ(r.size(), static_cast<std::int64_t>(kTotal));
  std::vector<Event> chunk;
  std::size_t n = 0;
  std::uint64_t sum_r = 0;
  TimeNs last = -1;
  while (r.read(chunk, kChunk)) {
    for (const auto& e : chunk) {
      sum_r += e.x + 7 * e.y + (e.p > 0);
      ASSERT_GE(e.t, last);
      last = e.t;
    }
    n += chunk.size();
  }
  EXPECT_EQ(n, kTotal);
  EXPECT_EQ(sum_r, sum_w);
  EXPECT_EQ(last, t);
  const long grown_kb = peak_rss_kb() - rss_before;
  // All events at once would take 10M * 16 B = 160 MB; the chunked path must stay far below.
  RecordProperty("peak_rss_growth_kb", static_cast<int>(grown_kb));
  std::printf("peak RSS growth over the 10M-event round trip: %ld kB\n", grown_kb);
  EXPECT_LT(grown_kb, 60 * 1024);
}

TEST(IoEvents, BadHdf5Files) {
  const auto dir = test::temp_dir("ev_bad_h5");
  const auto f = dir / "events.h5";
  write_raw_h5(f, {1, 5, 3}, {0, 1, 2}, {0, 0, 0}, {0, 1, 1});
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":/events/t[2]", "sorted");
  write_raw_h5(f, {1, 5, 6}, {0, 12, 2}, {0, 0, 0}, {0, 1, 1});
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":/events/x[1]", "outside the sensor");
  write_raw_h5(f, {1, 5, 6}, {0, 1, 2}, {0, 0, 0}, {0, 2, 1});
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":/events/p[1]", "not 0 or 1");
  write_raw_h5(f, {-1, 5, 6}, {0, 1, 2}, {0, 0, 0}, {0, 1, 1});
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":/events/t[0]", "negative");
  write_raw_h5(f, {1, 5, 6}, {0, 1}, {0, 0, 0}, {0, 1, 1});
  expect_error([&] { io::EventReader r(f); }, f.string() + ":/events/x", "has 2 entries");
  write_raw_h5(f, {1, 5, 6}, {0, 1, 2}, {0, 0, 0}, {}, true);
  expect_error([&] { io::EventReader r(f); }, f.string() + ":/events/p", "missing");
  std::ofstream(dir / "junk.h5") << "not hdf5";
  expect_error([&] { io::EventReader r(dir / "junk.h5"); }, (dir / "junk.h5").string(), "not a readable HDF5");
  expect_error([&] { io::EventReader r(dir / "none.h5"); }, (dir / "none.h5").string(), "does not exist");
}

// Files on which libhdf5 itself crashes (found by fuzz_events_h5, kept in
// tests/fuzz/hdf5_crashers/): the reader's guard turns the crash into a refusal, exit status 1
// with a message naming the file, never a signal.
TEST(IoEvents, CorruptHdf5ThatCrashesLibhdf5IsARefusal) {
  const fs::path dir = fs::path(TWIST_SOURCE_DIR) / "tests" / "fuzz" / "hdf5_crashers";
  ASSERT_TRUE(fs::is_directory(dir));
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const fs::path f = test::temp_dir("hdf5_crasher") / "events.h5";
    fs::copy_file(e.path(), f, fs::copy_options::overwrite_existing);
    EXPECT_EXIT(
        {
          try {
            io::read_all_events(f, 346, 260);
          } catch (const InputError& err) {
            std::fprintf(stderr, "twist: error: %s\n", err.what());
            std::_Exit(1);
          }
          std::_Exit(0);
        },
        ::testing::ExitedWithCode(1), "error: .*events\\.h5")
        << e.path();
    ++n;
  }
  EXPECT_GT(n, 0);
}

TEST(IoEvents, BadTextFiles) {
  const auto f = test::temp_dir("ev_bad_txt") / "events.txt";
  std::ofstream(f) << "0.1 1 1 1\n0.2 1 1\n";
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":2:", "expected 4 columns");
  std::ofstream(f) << "0.1 1 1 1\n0.05 1 1 0\n";
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":2:", "sorted");
  std::ofstream(f) << "0.1 1 1 1\nnan 1 1 0\n";
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":2:", "NaN");
  std::ofstream(f) << "0.1 1 10 1\n";
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":1:", "y = 10 is outside");
  std::ofstream(f) << "0.1 1 1 -1\n";
  expect_error([&] { io::read_all_events(f, 10, 10); }, f.string() + ":1:", "polarity -1");
}

TEST(IoEvents, WriterRefusesUnsortedAndLeavesNoFile) {
  const auto f = test::temp_dir("ev_w_bad") / "events.h5";
  {
    io::EventWriter w(f);
    const std::vector<Event> ev{{10, 0, 0, 1}, {5, 0, 0, 1}};
    EXPECT_THROW(w.write(ev), InputError);
  }
  EXPECT_FALSE(fs::exists(f));
  EXPECT_FALSE(fs::exists(f.string() + ".partial"));
}
