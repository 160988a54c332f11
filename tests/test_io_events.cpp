// LIBS: twist_io
// LABELS: unit
// Event streams: HDF5 and text round trips, chunked reading of a large file, bad input.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>

#include "h5_builder.h"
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

// --- the HDF5 layouts of public datasets ------------------------------------------------------
namespace {

// Raw columns as a dataset stores them: t in us.
template <class T, class P>
struct Raw {
  std::vector<T> t;
  std::vector<std::uint16_t> x, y;
  std::vector<P> p;
};

template <class T, class P>
Raw<T, P> random_raw(std::size_t n, std::uint64_t seed, std::int64_t t0, int width, int height) {
  std::mt19937_64 rng(seed);
  Raw<T, P> r;
  std::int64_t t = t0;
  for (std::size_t i = 0; i < n; ++i) {
    t += static_cast<std::int64_t>(rng() % 7);  // us; equal stamps kept, several events a millisecond
    r.t.push_back(static_cast<T>(t));
    r.x.push_back(static_cast<std::uint16_t>(rng() % width));
    r.y.push_back(static_cast<std::uint16_t>(rng() % height));
    r.p.push_back(static_cast<P>(rng() % 2));
  }
  return r;
}

// Every event read (in chunks of `chunk`) is the raw one with t_ns = (t + offset) * 1000.
template <class T, class P>
void expect_exact(const fs::path& f, const Raw<T, P>& raw, std::int64_t offset, const io::EventFileOptions& opt,
                  io::EventsFormat format, std::size_t chunk) {
  io::EventReader r(f, 640, 480, opt);
  EXPECT_EQ(r.format(), format);
  EXPECT_EQ(r.size(), static_cast<std::int64_t>(raw.t.size()));
  std::vector<Event> all, c;
  while (r.read(c, chunk)) all.insert(all.end(), c.begin(), c.end());
  ASSERT_EQ(all.size(), raw.t.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    ASSERT_EQ(all[i].t, (static_cast<std::int64_t>(raw.t[i]) + offset) * 1000) << i;
    ASSERT_EQ(all[i].x, raw.x[i]) << i;
    ASSERT_EQ(all[i].y, raw.y[i]) << i;
    ASSERT_EQ(all[i].p, raw.p[i] ? 1 : -1) << i;
  }
}

void write_dsec(const fs::path& f, const Raw<std::uint32_t, std::uint8_t>& r, std::int64_t offset,
                const std::vector<std::uint64_t>& ms) {
  test::H5Builder(f).put("/events/t", r.t).put("/events/x", r.x).put("/events/y", r.y).put("/events/p", r.p)
      .scalar("/t_offset", offset).put("/ms_to_idx", ms);
}

}  // namespace

// DSEC: t uint32 us relative to /t_offset (an epoch time in us, as DSEC's), ms_to_idx beside.
// Detected and forced, in chunks smaller and larger than the file: every event, times in ns.
TEST(IoEvents, DsecLayoutReadsBackExact) {
  const auto dir = test::temp_dir("ev_dsec");
  const fs::path f = dir / "events.h5";
  const auto raw = random_raw<std::uint32_t, std::uint8_t>(20000, 3, 17, 640, 480);
  const std::int64_t offset = 1'614'000'000'123'456;  // us since 1970, 2021
  write_dsec(f, raw, offset, test::ms_index(raw.t));
  for (const auto format : {io::EventsFormat::kAuto, io::EventsFormat::kDsec})
    for (const std::size_t chunk : {std::size_t{7}, std::size_t{4096}, std::size_t{1} << 20})
      expect_exact(f, raw, offset, {format, io::EventCamera::kLeft}, io::EventsFormat::kDsec, chunk);
  // The same events in the project's layout read as the same events.
  const auto dsec = io::read_all_events(f, 640, 480);
  io::write_events(dir / "twist.h5", dsec);
  EXPECT_EQ(io::read_all_events(dir / "twist.h5", 640, 480).size(), dsec.size());
  io::EventReader tw(dir / "twist.h5");
  EXPECT_EQ(tw.format(), io::EventsFormat::kTwist);
  // Without t_offset and ms_to_idx a forced DSEC read takes t as it is.
  test::H5Builder(dir / "bare.h5").put("/events/t", raw.t).put("/events/x", raw.x).put("/events/y", raw.y).put("/events/p", raw.p);
  expect_exact(dir / "bare.h5", raw, 0, {io::EventsFormat::kDsec, io::EventCamera::kLeft}, io::EventsFormat::kDsec, 999);
}

// M3ED: /prophesee/left and /prophesee/right, t int64 (left) or uint64 (right) us, p int8; the
// camera option picks the group (default left).
TEST(IoEvents, M3edLayoutReadsEitherCamera) {
  const fs::path f = test::temp_dir("ev_m3ed") / "data.h5";
  const auto left = random_raw<std::int64_t, std::int8_t>(9000, 5, 0, 640, 480);
  const auto right = random_raw<std::uint64_t, std::int8_t>(7000, 6, 40, 640, 480);
  test::H5Builder(f)
      .put("/prophesee/left/t", left.t).put("/prophesee/left/x", left.x).put("/prophesee/left/y", left.y)
      .put("/prophesee/left/p", left.p).put("/prophesee/left/ms_map_idx", test::ms_index(left.t))
      .put("/prophesee/right/t", right.t).put("/prophesee/right/x", right.x).put("/prophesee/right/y", right.y)
      .put("/prophesee/right/p", right.p).put("/prophesee/right/ms_map_idx", test::ms_index(right.t))
      .put("/ovc/ts", std::vector<std::int64_t>{0, 40000});
  for (const auto format : {io::EventsFormat::kAuto, io::EventsFormat::kM3ed}) {
    expect_exact(f, left, 0, {format, io::EventCamera::kLeft}, io::EventsFormat::kM3ed, 1000);
    expect_exact(f, right, 0, {format, io::EventCamera::kRight}, io::EventsFormat::kM3ed, 1 << 20);
  }
  expect_exact(f, left, 0, {}, io::EventsFormat::kM3ed, 333);  // default: left
}

// Each refusal names the file and the dataset (and index) at fault.
TEST(IoEvents, BadDsecAndM3edFiles) {
  const auto dir = test::temp_dir("ev_bad_layouts");
  const fs::path f = dir / "events.h5";
  const std::string F = f.string();
  auto raw = random_raw<std::uint32_t, std::uint8_t>(5000, 9, 100, 640, 480);
  const std::int64_t off = 1000;
  auto ms = test::ms_index(raw.t);
  // A missing dataset: the error lists what the file holds.
  test::H5Builder(f).put("/events/t", raw.t).put("/events/x", raw.x).put("/events/y", raw.y).scalar("/t_offset", off).put("/ms_to_idx", ms);
  expect_error([&] { io::EventReader r(f); }, F + ":/events/p", "dataset is missing (reading the DSEC layout); the file holds /events, /events/t");
  // ms_to_idx that disagrees with the times at one entry, and one too short.
  auto bad = ms;
  bad[3] += 1;
  write_dsec(f, raw, off, bad);
  expect_error([&] { io::read_all_events(f, 640, 480); }, F + ":/ms_to_idx[3]", "the first event at or after 3 ms is /events/t[");
  bad = ms;
  bad.back() -= 1;  // the closing entry must be the event count
  write_dsec(f, raw, off, bad);
  expect_error([&] { io::read_all_events(f, 640, 480); }, F + ":/ms_to_idx[" + std::to_string(ms.size() - 1) + "]",
               "the entry must be the event count, 5000");
  bad = ms;
  bad.resize(ms.size() - 3);
  write_dsec(f, raw, off, bad);
  expect_error([&] { io::EventReader r(f); }, F + ":/ms_to_idx", "has " + std::to_string(bad.size()) + " entries");
  bad = ms;
  bad.resize(ms.size() + 2000, raw.t.size());
  write_dsec(f, raw, off, bad);
  expect_error([&] { io::EventReader r(f); }, F + ":/ms_to_idx", "it does not index these events");
  // Unsorted times (the index is left out: the order is what fails).
  auto unsorted = raw;
  std::swap(unsorted.t[10], unsorted.t[40]);
  test::H5Builder(f).put("/events/t", unsorted.t).put("/events/x", raw.x).put("/events/y", raw.y).put("/events/p", raw.p).scalar("/t_offset", off);
  expect_error([&] { io::read_all_events(f, 640, 480); }, F + ":/events/t[", "events must be sorted");
  // Outside the sensor, a wrong polarity, a wrong type, a bad t_offset, a time beyond int64 ns.
  auto wide = raw;
  wide.x[4] = 640;
  write_dsec(f, wide, off, ms);
  expect_error([&] { io::read_all_events(f, 640, 480); }, F + ":/events/x[4]", "x = 640 is outside the sensor (width 640)");
  auto pol = raw;
  pol.p[8] = 2;
  write_dsec(f, pol, off, ms);
  expect_error([&] { io::read_all_events(f, 640, 480); }, F + ":/events/p[8]", "polarity 2 is not 0 or 1");
  std::vector<double> ft(raw.t.begin(), raw.t.end());
  test::H5Builder(f).put("/events/t", ft).put("/events/x", raw.x).put("/events/y", raw.y).put("/events/p", raw.p).put("/ms_to_idx", ms);
  expect_error([&] { io::EventReader r(f); }, F + ":/events/t", "wrong type, expected an integer (us)");
  test::H5Builder(f).put("/events/t", raw.t).put("/events/x", raw.x).put("/events/y", raw.y).put("/events/p", raw.p)
      .put("/t_offset", std::vector<std::int64_t>{1, 2}).put("/ms_to_idx", ms);
  expect_error([&] { io::EventReader r(f); }, F + ":/t_offset", "must be one integer");
  write_dsec(f, raw, std::int64_t{1} << 60, ms);
  expect_error([&] { io::read_all_events(f); }, F + ":/events/t[0]", "beyond the int64 nanosecond range");
  write_dsec(f, raw, -1'000'000, ms);
  expect_error([&] { io::read_all_events(f); }, F + ":/events/t[0]", "negative timestamp");

  // M3ED: the camera asked for is missing; a polarity of -1 (int8) is not 0/1.
  const auto m3 = random_raw<std::int64_t, std::int8_t>(3000, 4, 0, 640, 480);
  auto put_m3ed = [&](const Raw<std::int64_t, std::int8_t>& r) {
    test::H5Builder(f).put("/prophesee/left/t", r.t).put("/prophesee/left/x", r.x).put("/prophesee/left/y", r.y)
        .put("/prophesee/left/p", r.p).put("/prophesee/left/ms_map_idx", test::ms_index(r.t));
  };
  put_m3ed(m3);
  expect_error([&] { io::EventReader r(f, 0, 0, {io::EventsFormat::kAuto, io::EventCamera::kRight}); }, F + ":/prophesee/right",
               "group is missing (reading the M3ED layout); the file holds /prophesee, /prophesee/left");
  auto neg = m3;
  neg.p[11] = -1;
  put_m3ed(neg);
  expect_error([&] { io::read_all_events(f); }, F + ":/prophesee/left/p[11]", "polarity -1 is not 0 or 1");
  auto m3ms = test::ms_index(m3.t);
  m3ms[2] = m3ms[1];  // the index of ms 1 given again for ms 2
  test::H5Builder(f).put("/prophesee/left/t", m3.t).put("/prophesee/left/x", m3.x).put("/prophesee/left/y", m3.y)
      .put("/prophesee/left/p", m3.p).put("/prophesee/left/ms_map_idx", m3ms);
  expect_error([&] { io::read_all_events(f); }, F + ":/prophesee/left/ms_map_idx[2]", "the first event at or after 2 ms");
  // A forced layout the file does not have, and a file of no known layout.
  write_dsec(f, raw, off, ms);
  expect_error([&] { io::EventReader r(f, 0, 0, {io::EventsFormat::kM3ed, io::EventCamera::kLeft}); }, F + ":/prophesee/left",
               "the file holds /events, /events/p");
  test::H5Builder(f).put("/cam/ev_ts", raw.t).put("/cam/ev_xy", raw.x);
  expect_error([&] { io::EventReader r(f); }, F + ": no event datasets of a known layout",
               "the file holds /cam, /cam/ev_ts, /cam/ev_xy");
  // The twist layout forced on a DSEC file: t is not int64 ns.
  write_dsec(f, raw, off, ms);
  expect_error([&] { io::EventReader r(f, 0, 0, {io::EventsFormat::kTwist, io::EventCamera::kLeft}); }, F + ":/events/t",
               "wrong type, expected int64 (ns; a DSEC file has /t_offset and /ms_to_idx beside /events)");
  // An HDF5 layout forced on a text file.
  std::ofstream(dir / "events.txt") << "0.1 1 1 1\n";
  expect_error([&] { io::EventReader r(dir / "events.txt", 0, 0, {io::EventsFormat::kDsec, io::EventCamera::kLeft}); },
               (dir / "events.txt").string(), "this is a text file");
}

// DSEC compresses with Blosc (HDF5 filter 32001), a plugin Debian's libhdf5 does not carry: the
// refusal names the filter and the package, not just "read error". With the filter absent from
// the file the same events read.
TEST(IoEvents, UnavailableCompressionFilterIsNamed) {
  const fs::path f = test::temp_dir("ev_blosc") / "events.h5";
  const auto raw = random_raw<std::uint32_t, std::uint8_t>(3000, 2, 0, 640, 480);
  if (H5Zfilter_avail(32001) > 0) GTEST_SKIP() << "this libhdf5 has a Blosc plugin";
  test::H5Builder(f).put("/events/t", raw.t, 32001).put("/events/x", raw.x).put("/events/y", raw.y).put("/events/p", raw.p)
      .scalar("/t_offset", std::int64_t{0}).put("/ms_to_idx", test::ms_index(raw.t));
  expect_error([&] { io::EventReader r(f); }, f.string() + ":/events/t",
               "compressed with HDF5 filter 32001 (Blosc), which this libhdf5 cannot load: install its HDF5 plugin (Debian: "
               "hdf5-filter-plugin-blosc-serial");
  write_dsec(f, raw, 0, test::ms_index(raw.t));
  expect_exact(f, raw, 0, {}, io::EventsFormat::kDsec, 1 << 20);
}
