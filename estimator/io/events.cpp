#include "twist/io/events.h"

#include <hdf5.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "twist/error.h"
#include "twist/io/text.h"

namespace twist::io {
namespace {

// io(memory space, file space) on entries [off, off + cnt) of a 1-D dataset (a read or a write).
template <class Io>
herr_t on_slab(hid_t dataset, hsize_t off, hsize_t cnt, Io io) {
  const hid_t fspace = H5Dget_space(dataset);
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &off, nullptr, &cnt, nullptr);
  const hid_t mspace = H5Screate_simple(1, &cnt, nullptr);
  const herr_t err = io(mspace, fspace);
  H5Sclose(mspace);
  H5Sclose(fspace);
  return err;
}

// libhdf5 1.10 (Debian 12) can crash on a corrupt file: fuzz_events_h5 found files that make it
// read through a NULL pointer inside H5Lexists (its metadata cache takes a size from the file
// and does not check the allocation). While libhdf5 works on a file, a SIGSEGV, SIGBUS or
// SIGFPE therefore ends the process as a refused input does: "<tool>: error: FILE: ..." and exit
// status 1, instead of a crash. The outputs stay under their temporary names (*.partial). The
// handler is process state by nature; it is installed only inside the guard, and the fuzz
// build leaves it out so that libFuzzer still sees what libhdf5 does.
class Hdf5CrashGuard {
 public:
  explicit Hdf5CrashGuard(const std::string& file) {
#ifndef TWIST_FUZZING
    if (depth_++ > 0) return;
    const std::string m = std::string(program_invocation_short_name) + ": error: " + file +
                          ": libhdf5 crashed reading this file (a corrupt HDF5 file)\n";
    length_ = std::min(m.size(), sizeof(message_));
    std::memcpy(message_, m.data(), length_);
    struct sigaction sa {};
    sa.sa_handler = &Hdf5CrashGuard::on_signal;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &saved_[i]);
#else
    (void)file;
#endif
  }
  ~Hdf5CrashGuard() {
#ifndef TWIST_FUZZING
    if (--depth_ > 0) return;
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &saved_[i], nullptr);
#endif
  }
  Hdf5CrashGuard(const Hdf5CrashGuard&) = delete;
  Hdf5CrashGuard& operator=(const Hdf5CrashGuard&) = delete;

 private:
  static void on_signal(int) {
    [[maybe_unused]] const ssize_t n = ::write(2, message_, length_);  // async-signal-safe
    ::_exit(1);
  }
  static constexpr int kSignals[3] = {SIGSEGV, SIGBUS, SIGFPE};
  static inline int depth_ = 0;
  static inline char message_[1024] = {};
  static inline std::size_t length_ = 0;
  static inline struct sigaction saved_[3] = {};
};

// HDF5 prints its own error stack to stderr by default; we report errors ourselves. Holds the
// crash guard for the file it works on.
class QuietHdf5 {
 public:
  explicit QuietHdf5(const std::string& file) : guard_(file) {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

 private:
  Hdf5CrashGuard guard_;
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

const char* const kNames[4] = {"t", "x", "y", "p"};

bool is_h5(const fs::path& f) { return f.extension() == ".h5" || f.extension() == ".hdf5"; }

}  // namespace

// ------------------------------------------------------------------------------------------
namespace {

// Whether the link `path` ("/a/b/c") exists; H5Lexists needs every parent to exist first.
bool link_exists(hid_t file, const std::string& path) {
  for (std::size_t i = path.find('/', 1);; i = path.find('/', i + 1)) {
    const std::string part = path.substr(0, i);
    if (H5Lexists(file, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (i == std::string::npos) return true;
  }
}

// "/a, /a/b, ..." of every link in the file (the first 16), for the error that none fits.
std::string file_contents(hid_t file) {
  struct Acc {
    std::vector<std::string> names;
    std::size_t total = 0;
  } acc;
  auto cb = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
    auto* a = static_cast<Acc*>(data);
    if (a->names.size() < 16) a->names.push_back(std::string("/") + name);
    ++a->total;
    return 0;
  };
  H5Lvisit(file, H5_INDEX_NAME, H5_ITER_INC, cb, &acc);
  if (acc.total == 0) return "nothing";
  std::string s;
  for (const auto& n : acc.names) s += (s.empty() ? "" : ", ") + n;
  if (acc.total > acc.names.size()) s += " and " + std::to_string(acc.total - acc.names.size()) + " more";
  return s;
}

const char* format_name(EventsFormat f) {
  switch (f) {
    case EventsFormat::kTwist: return "twist";
    case EventsFormat::kDsec: return "DSEC";
    case EventsFormat::kM3ed: return "M3ED";
    default: return "auto";
  }
}

// Where a layout keeps its datasets, and how its times read.
struct Layout {
  EventsFormat format = EventsFormat::kTwist;
  std::string group = "/events";  // holds t, x, y, p
  std::string ms_index;           // index of the first event of each millisecond; empty if none
  std::string offset;             // int64 us added to every t; empty if none
  std::int64_t ns_per_tick = 1;   // 1: t in ns; 1000: t in us
};

const char* const kLayouts =
    "twist: /events/{t,x,y,p} with t int64 ns; DSEC: /events/{t,x,y,p} with t in us, /t_offset and "
    "/ms_to_idx; M3ED: /prophesee/left|right/{t,x,y,p} with t in us and ms_map_idx";

Layout find_layout(hid_t file, const std::string& name, const EventFileOptions& opt) {
  EventsFormat f = opt.format;
  if (f == EventsFormat::kAuto) {
    if (link_exists(file, "/prophesee")) {
      f = EventsFormat::kM3ed;
    } else if (link_exists(file, "/events")) {
      f = link_exists(file, "/t_offset") || link_exists(file, "/ms_to_idx") ? EventsFormat::kDsec : EventsFormat::kTwist;
    } else {
      throw InputError(name, "", std::string("no event datasets of a known layout (") + kLayouts + "); the file holds " +
                                     file_contents(file));
    }
  }
  Layout l;
  l.format = f;
  if (f == EventsFormat::kDsec) {
    l.ns_per_tick = 1000;
    if (link_exists(file, "/t_offset")) l.offset = "/t_offset";
    if (link_exists(file, "/ms_to_idx")) l.ms_index = "/ms_to_idx";
  } else if (f == EventsFormat::kM3ed) {
    l.ns_per_tick = 1000;
    l.group = std::string("/prophesee/") + (opt.camera == EventCamera::kRight ? "right" : "left");
    if (link_exists(file, l.group + "/ms_map_idx")) l.ms_index = l.group + "/ms_map_idx";
  }
  if (!link_exists(file, l.group)) {
    throw InputError(name, l.group, std::string("group is missing (reading the ") + format_name(f) +
                                        " layout); the file holds " + file_contents(file));
  }
  return l;
}

// A dataset's filters that this libhdf5 cannot run (DSEC compresses with Blosc, 32001): named
// before a read fails with nothing better than "read error".
void check_filters(hid_t ds, const std::string& name, const std::string& path) {
  const hid_t dcpl = H5Dget_create_plist(ds);
  const int n = H5Pget_nfilters(dcpl);
  for (int i = 0; i < n; ++i) {
    unsigned flags = 0, cfg = 0;
    size_t nvals = 0;
    char fname[64] = "";
    const H5Z_filter_t id = H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &nvals, nullptr, sizeof fname, fname, &cfg);
    if (id >= 0 && H5Zfilter_avail(id) <= 0) {
      H5Pclose(dcpl);
      throw InputError(name, path, "compressed with HDF5 filter " + std::to_string(id) +
                                       (id == 32001 ? " (Blosc)" : fname[0] ? std::string(" (") + fname + ")" : std::string()) +
                                       ", which this libhdf5 cannot load: install its HDF5 plugin (Debian: "
                                       "hdf5-filter-plugin-blosc-serial for Blosc) or set HDF5_PLUGIN_PATH");
    }
  }
  H5Pclose(dcpl);
}

// The extent of a 1-D dataset; a located error otherwise.
hsize_t extent_1d(hid_t ds, const std::string& name, const std::string& path) {
  const hid_t space = H5Dget_space(ds);
  const int rank = H5Sget_simple_extent_ndims(space);
  hsize_t dim = 0;
  if (rank == 1) H5Sget_simple_extent_dims(space, &dim, nullptr);
  H5Sclose(space);
  if (rank != 1) throw InputError(name, path, "dataset must be one-dimensional");
  return dim;
}

struct IntType {
  bool integer = false;
  size_t size = 0;
  bool is_signed = false;
};
IntType int_type(hid_t ds) {
  const hid_t type = H5Dget_type(ds);
  IntType t{H5Tget_class(type) == H5T_INTEGER, H5Tget_size(type), H5Tget_sign(type) == H5T_SGN_2};
  H5Tclose(type);
  return t;
}

}  // namespace

struct EventReader::Impl {
  std::string name;
  int width = 0, height = 0;
  EventFileOptions opt;
  TimeNs last_t = -1;
  // txt
  std::unique_ptr<LineReader> txt;
  // h5
  Layout layout;
  hid_t file = -1;
  hid_t ds[4] = {-1, -1, -1, -1};
  hid_t ms_ds = -1;              // the millisecond index, when the layout has one
  hsize_t n = 0, pos = 0;
  std::int64_t offset = 0;       // t_offset, in the file's ticks
  bool p_signed = false;         // p stored as int8 (M3ED) rather than uint8
  std::vector<std::int64_t> bt;
  std::vector<std::uint16_t> bx, by;
  std::vector<std::uint8_t> bp;
  // The millisecond index, checked as the events pass: entry m must be the index of the first
  // event whose t (before t_offset, in us) is at or after m ms. Read in slices of kMsSlice.
  static constexpr hsize_t kMsSlice = 1 << 14;
  // Entries after the last event's millisecond (each = the event count) accepted: DSEC writes one
  // closing entry; more than a second of them is not an index of these events.
  static constexpr hsize_t kMsTrailing = 1000;
  hsize_t ms_len = 0, ms_next = 0, ms_off = 0;
  std::vector<std::int64_t> ms_buf;

  ~Impl() {
    if (file < 0) return;
    QuietHdf5 quiet(name);
    close_h5();
  }
  void close_h5() {
    for (hid_t& d : ds) {
      if (d >= 0) H5Dclose(d);
      d = -1;
    }
    if (ms_ds >= 0) H5Dclose(ms_ds);
    ms_ds = -1;
    if (file >= 0) H5Fclose(file);
    file = -1;
  }

  std::string path_of(const char* dataset) const { return layout.group + "/" + dataset; }
  [[noreturn]] void fail_h5(const char* dataset, hsize_t index, const std::string& problem) const {
    throw InputError(name, path_of(dataset) + "[" + std::to_string(index) + "]", problem);
  }
  [[noreturn]] void fail_ms(hsize_t m, const std::string& problem) const {
    throw InputError(name, layout.ms_index + "[" + std::to_string(m) + "]", problem);
  }

  hid_t open_dataset(const std::string& path) {
    if (!link_exists(file, path)) {
      throw InputError(name, path, std::string("dataset is missing (reading the ") + format_name(layout.format) +
                                       " layout); the file holds " + file_contents(file));
    }
    const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    if (d < 0) throw InputError(name, path, "cannot open dataset");
    try {
      check_filters(d, name, path);
    } catch (...) {
      H5Dclose(d);  // an open dataset would keep the file open in libhdf5 after H5Fclose
      throw;
    }
    return d;
  }

  void open_h5() {
    QuietHdf5 quiet(name);
    file = H5Fopen(name.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) throw InputError(name, "", "not a readable HDF5 file");
    layout = find_layout(file, name, opt);
    const bool twist = layout.format == EventsFormat::kTwist;
    for (int i = 0; i < 4; ++i) {
      const std::string path = path_of(kNames[i]);
      ds[i] = open_dataset(path);
      const IntType t = int_type(ds[i]);
      bool ok = t.integer;
      const char* want = "";
      if (i == 0) {
        // twist: int64 ns. DSEC and M3ED: any integer of us (uint32 in DSEC, int64 or uint64 in M3ED).
        ok = ok && (twist ? t.size == 8 && t.is_signed : t.size <= 8);
        want = twist ? "int64 (ns; a DSEC file has /t_offset and /ms_to_idx beside /events)" : "an integer (us)";
      } else if (i < 3) {
        ok = ok && t.size == 2 && !t.is_signed;
        want = "uint16";
      } else {
        ok = ok && t.size == 1 && (!twist || !t.is_signed);
        want = twist ? "uint8" : "uint8 or int8";
        p_signed = t.is_signed;
      }
      if (!ok) throw InputError(name, path, std::string("wrong type, expected ") + want);
      const hsize_t dim = extent_1d(ds[i], name, path);
      if (i == 0) {
        n = dim;
      } else if (dim != n) {
        throw InputError(name, path, "has " + std::to_string(dim) + " entries but " + path_of("t") + " has " + std::to_string(n));
      }
    }
    offset = 0;
    if (!layout.offset.empty()) {
      const hid_t d = open_dataset(layout.offset);
      const hid_t space = H5Dget_space(d);
      const hssize_t count = H5Sget_simple_extent_npoints(space);
      H5Sclose(space);
      const bool ok = int_type(d).integer && count == 1 && H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &offset) >= 0;
      H5Dclose(d);
      if (!ok) throw InputError(name, layout.offset, "must be one integer (us added to every t)");
    }
    if (!layout.ms_index.empty()) {
      ms_ds = open_dataset(layout.ms_index);
      if (!int_type(ms_ds).integer) throw InputError(name, layout.ms_index, "wrong type, expected an integer index");
      ms_len = extent_1d(ms_ds, name, layout.ms_index);
      check_ms_length();
    }
  }

  // The index has an entry for the millisecond of every event (the last event's included) and
  // at most kMsTrailing after it: its length, checked from the last time alone.
  void check_ms_length() {
    std::int64_t last_ms = -1;
    if (n > 0) {
      std::vector<std::int64_t> last;
      read_slab(0, H5T_NATIVE_INT64, n - 1, 1, last);
      if (last[0] >= 0) last_ms = last[0] / 1000;
    }
    const std::string events = "the last event (" + path_of("t") + "[" + std::to_string(n ? n - 1 : 0) + "]) is in ms " +
                               std::to_string(last_ms);
    if (static_cast<std::int64_t>(ms_len) < last_ms + 1)
      throw InputError(name, layout.ms_index, "has " + std::to_string(ms_len) + " entries (ms 0 to " +
                                                  std::to_string(static_cast<std::int64_t>(ms_len) - 1) + ") but " + events);
    if (ms_len > static_cast<hsize_t>(last_ms + 1) + kMsTrailing)
      throw InputError(name, layout.ms_index, "has " + std::to_string(ms_len) + " entries but " + events +
                                                  ": it does not index these events");
  }

  std::int64_t ms_entry(hsize_t m) {
    if (m < ms_off || m >= ms_off + ms_buf.size()) {
      const hsize_t cnt = std::min(kMsSlice, ms_len - m);
      ms_buf.resize(cnt);
      const herr_t err = on_slab(ms_ds, m, cnt, [&](hid_t mspace, hid_t fspace) {
        return H5Dread(ms_ds, H5T_NATIVE_INT64, mspace, fspace, H5P_DEFAULT, ms_buf.data());
      });
      if (err < 0) fail_ms(m, "read error");
      ms_off = m;
    }
    return ms_buf[m - ms_off];
  }
  // Event `idx` has the raw time `t` (us, before t_offset): the entries of every millisecond it
  // reaches must point at it.
  void check_ms(std::int64_t t, hsize_t idx) {
    while (ms_next < ms_len && t >= 0 && static_cast<std::int64_t>(ms_next) <= t / 1000) {
      const std::int64_t v = ms_entry(ms_next);
      if (v != static_cast<std::int64_t>(idx))
        fail_ms(ms_next, "is " + std::to_string(v) + " but the first event at or after " + std::to_string(ms_next) +
                             " ms is " + path_of("t") + "[" + std::to_string(idx) + "] = " + std::to_string(t) + " us");
      ++ms_next;
    }
  }
  // After the last event: the remaining entries point past it.
  void check_ms_end() {
    for (; ms_next < ms_len; ++ms_next) {
      const std::int64_t v = ms_entry(ms_next);
      if (v != static_cast<std::int64_t>(n))
        fail_ms(ms_next, "is " + std::to_string(v) + " but no event is at or after " + std::to_string(ms_next) +
                             " ms (the entry must be the event count, " + std::to_string(n) + ")");
    }
  }

  template <class T>
  void read_slab(int i, hid_t type, hsize_t off, hsize_t cnt, std::vector<T>& buf) {
    buf.resize(cnt);
    const herr_t err = on_slab(ds[i], off, cnt, [&](hid_t mspace, hid_t fspace) {
      return H5Dread(ds[i], type, mspace, fspace, H5P_DEFAULT, buf.data());
    });
    if (err < 0) fail_h5(kNames[i], off, "read error");
  }

  // libhdf5 keeps what it learns of a dataset's chunks (index nodes in its metadata cache) for
  // as long as the file is open: reading a 60 s recording (12 k chunks a dataset) front to back
  // grew the RSS by 17 MB, 45% of twist-estimate's. A reopen every kReopenEvery reads lets it
  // go (the file is checked again as at the start); the growth is then 0.3 MB.
  static constexpr int kReopenEvery = 256;
  int reads_since_open = 0;
  void reopen() {
    {
      QuietHdf5 quiet(name);
      close_h5();
    }
    const hsize_t had = n, had_ms = ms_len;
    const std::int64_t had_offset = offset;
    open_h5();
    if (n != had || ms_len != had_ms || offset != had_offset) throw InputError(name, "", "the file changed while it was read");
    ms_buf.clear();  // read again through the new handle
    reads_since_open = 0;
  }

  // The time of event `idx` in ns from its raw value (the file's ticks).
  TimeNs to_ns(std::int64_t raw, hsize_t idx) const {
    if (layout.ns_per_tick == 1) return raw;
    std::int64_t s = 0, ns = 0;
    if (__builtin_add_overflow(raw, offset, &s) || __builtin_mul_overflow(s, layout.ns_per_tick, &ns))
      fail_h5("t", idx, "t = " + std::to_string(raw) + " us + t_offset " + std::to_string(offset) +
                            " us is beyond the int64 nanosecond range");
    return ns;
  }

  bool read_h5(std::vector<Event>& out, std::size_t max) {
    out.clear();
    if (pos >= n) return false;
    if (++reads_since_open > kReopenEvery) reopen();
    QuietHdf5 quiet(name);
    const hsize_t cnt = std::min<hsize_t>(max, n - pos);
    read_slab(0, H5T_NATIVE_INT64, pos, cnt, bt);
    read_slab(1, H5T_NATIVE_UINT16, pos, cnt, bx);
    read_slab(2, H5T_NATIVE_UINT16, pos, cnt, by);
    read_slab(3, p_signed ? H5T_NATIVE_INT8 : H5T_NATIVE_UINT8, pos, cnt, bp);
    out.resize(cnt);
    if (layout.ns_per_tick == 1 && ms_ds < 0 && !p_signed && fast_slab(out, cnt)) {
      pos += cnt;
      return true;
    }
    for (hsize_t k = 0; k < cnt; ++k) {
      const hsize_t idx = pos + k;
      const TimeNs t = to_ns(bt[k], idx);
      if (t < 0) fail_h5("t", idx, "negative timestamp " + std::to_string(t) + (layout.ns_per_tick == 1 ? "" : " ns"));
      if (t < last_t) fail_h5("t", idx, "timestamp " + std::to_string(t) + " is before the previous one (" + std::to_string(last_t) + "): events must be sorted");
      if (width > 0 && bx[k] >= width) fail_h5("x", idx, "x = " + std::to_string(bx[k]) + " is outside the sensor (width " + std::to_string(width) + ")");
      if (height > 0 && by[k] >= height) fail_h5("y", idx, "y = " + std::to_string(by[k]) + " is outside the sensor (height " + std::to_string(height) + ")");
      const int p = p_signed ? static_cast<int>(static_cast<std::int8_t>(bp[k])) : bp[k];
      if (p != 0 && p != 1) fail_h5("p", idx, "polarity " + std::to_string(p) + " is not 0 or 1");
      if (ms_ds >= 0) check_ms(bt[k], idx);
      last_t = t;
      out[k] = {t, bx[k], by[k], static_cast<std::int8_t>(p ? 1 : -1)};
    }
    pos += cnt;
    if (pos == n && ms_ds >= 0) check_ms_end();
    return true;
  }

  // The slab of a file in ns without a millisecond index: one pass that only asks whether any
  // event breaks a rule (branch-free, so it vectorises), then the copy. False, and nothing
  // consumed, when one does: the checked loop then names the first.
  bool fast_slab(std::vector<Event>& out, hsize_t cnt) {
    const std::int64_t W = width > 0 ? width : 65536, H = height > 0 ? height : 65536;
    bool bad = false;
    std::int64_t prev = last_t;
    for (hsize_t k = 0; k < cnt; ++k) {
      const std::int64_t t = bt[k];
      bad |= (t < 0) | (t < prev) | (bx[k] >= W) | (by[k] >= H) | (bp[k] > 1);
      prev = t;
    }
    if (bad) return false;
    for (hsize_t k = 0; k < cnt; ++k) out[k] = {bt[k], bx[k], by[k], static_cast<std::int8_t>(bp[k] ? 1 : -1)};
    if (cnt > 0) last_t = bt[cnt - 1];
    return true;
  }

  bool read_txt(std::vector<Event>& out, std::size_t max) {
    out.clear();
    while (out.size() < max && txt->next()) {
      const LineReader& r = *txt;
      r.expect_fields(4);
      const double ts = r.get_double(0);
      if (ts < 0) r.fail("negative timestamp");
      if (ts >= kMaxTimeSeconds) r.fail("timestamp " + std::string(r.fields()[0]) + " s is beyond the int64 nanosecond range");
      const TimeNs t = s_to_ns(ts);
      if (t < last_t) r.fail("timestamp is before the previous one: events must be sorted");
      const std::int64_t x = r.get_int(1), y = r.get_int(2), p = r.get_int(3);
      const std::int64_t wmax = width > 0 ? width : 65536, hmax = height > 0 ? height : 65536;
      if (x < 0 || x >= wmax) r.fail("x = " + std::to_string(x) + " is outside the sensor (width " + std::to_string(wmax) + ")");
      if (y < 0 || y >= hmax) r.fail("y = " + std::to_string(y) + " is outside the sensor (height " + std::to_string(hmax) + ")");
      if (p != 0 && p != 1) r.fail("polarity " + std::to_string(p) + " is not 0 or 1");
      last_t = t;
      out.push_back({t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), static_cast<std::int8_t>(p ? 1 : -1)});
    }
    return !out.empty();
  }
};

EventReader::EventReader(const fs::path& file, int width, int height, const EventFileOptions& opt)
    : impl_(std::make_unique<Impl>()) {
  impl_->name = file.string();
  impl_->width = width;
  impl_->height = height;
  impl_->opt = opt;
  if (!fs::exists(file)) throw InputError(impl_->name, "", "file does not exist");
  if (is_h5(file)) {
    impl_->open_h5();
  } else {
    if (opt.format == EventsFormat::kDsec || opt.format == EventsFormat::kM3ed)
      throw InputError(impl_->name, "", std::string("the events format is ") + format_name(opt.format) +
                                            " (an HDF5 layout) but this is a text file (.h5 or .hdf5 is HDF5)");
    impl_->txt = std::make_unique<LineReader>(file, ' ');
  }
}
EventReader::~EventReader() = default;
EventReader::EventReader(EventReader&&) noexcept = default;
EventReader& EventReader::operator=(EventReader&&) noexcept = default;

bool EventReader::read(std::vector<Event>& out, std::size_t max) {
  if (max == 0) max = 1;
  return impl_->txt ? impl_->read_txt(out, max) : impl_->read_h5(out, max);
}

std::int64_t EventReader::size() const { return impl_->txt ? -1 : static_cast<std::int64_t>(impl_->n); }
EventsFormat EventReader::format() const { return impl_->txt ? EventsFormat::kTwist : impl_->layout.format; }

// ------------------------------------------------------------------------------------------
struct EventWriter::Impl {
  fs::path path, tmp;
  bool h5 = true;
  bool closed = false;
  std::uint64_t count = 0;
  TimeNs last_t = -1;
  // h5
  hid_t file = -1;
  hid_t ds[4] = {-1, -1, -1, -1};
  std::vector<std::int64_t> bt;
  std::vector<std::uint16_t> bx, by;
  std::vector<std::uint8_t> bp;
  static constexpr hsize_t kChunk = 1 << 16;
  // txt
  std::ofstream txt;
  std::string line;

  void release() {
    for (hid_t& d : ds) {
      if (d >= 0) H5Dclose(d);
      d = -1;
    }
    if (file >= 0) H5Fclose(file);
    file = -1;
  }
  ~Impl() {
    if (!closed) {
      release();
      txt.close();
      std::error_code ec;
      fs::remove(tmp, ec);
    }
  }

  void open() {
    tmp = path;
    tmp += ".partial";
    if (path.has_parent_path()) fs::create_directories(path.parent_path());
    h5 = is_h5(path);
    if (!h5) {
      txt.open(tmp, std::ios::binary | std::ios::trunc);
      if (!txt) throw InputError(path.string(), "", "cannot open for writing");
      return;
    }
    QuietHdf5 quiet(path.string());
    file = H5Fcreate(tmp.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) throw InputError(path.string(), "", "cannot create HDF5 file");
    // No modification times in the file: the same events must give the same bytes.
    const hid_t gplist = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_obj_track_times(gplist, false);
    const hid_t group = H5Gcreate2(file, "/events", H5P_DEFAULT, gplist, H5P_DEFAULT);
    H5Pclose(gplist);
    const hid_t types[4] = {H5T_STD_I64LE, H5T_STD_U16LE, H5T_STD_U16LE, H5T_STD_U8LE};
    hsize_t dim = 0, maxdim = H5S_UNLIMITED, chunk = kChunk;
    for (int i = 0; i < 4; ++i) {
      const hid_t space = H5Screate_simple(1, &dim, &maxdim);
      const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
      H5Pset_chunk(plist, 1, &chunk);
      H5Pset_obj_track_times(plist, false);
      ds[i] = H5Dcreate2(group, kNames[i], types[i], space, H5P_DEFAULT, plist, H5P_DEFAULT);
      H5Pclose(plist);
      H5Sclose(space);
      if (ds[i] < 0) throw InputError(path.string(), std::string("/events/") + kNames[i], "cannot create dataset");
    }
    H5Gclose(group);
  }

  template <class T>
  void append(int i, hid_t type, const std::vector<T>& buf) {
    const hsize_t off = count, cnt = buf.size(), total = count + buf.size();
    H5Dset_extent(ds[i], &total);
    const herr_t err = on_slab(ds[i], off, cnt, [&](hid_t mspace, hid_t fspace) {
      return H5Dwrite(ds[i], type, mspace, fspace, H5P_DEFAULT, buf.data());
    });
    if (err < 0) throw InputError(path.string(), std::string("/events/") + kNames[i], "write error");
  }

  void flush() {
    if (!h5) {
      txt << line;
      line.clear();
      return;
    }
    if (bt.empty()) return;
    QuietHdf5 quiet(path.string());
    append(0, H5T_NATIVE_INT64, bt);
    append(1, H5T_NATIVE_UINT16, bx);
    append(2, H5T_NATIVE_UINT16, by);
    append(3, H5T_NATIVE_UINT8, bp);
    count += bt.size();
    bt.clear();
    bx.clear();
    by.clear();
    bp.clear();
  }
};

EventWriter::EventWriter(const fs::path& file) : impl_(std::make_unique<Impl>()) {
  impl_->path = file;
  impl_->open();
}
EventWriter::~EventWriter() = default;
EventWriter::EventWriter(EventWriter&&) noexcept = default;
EventWriter& EventWriter::operator=(EventWriter&&) noexcept = default;

void EventWriter::write(const Event* e, std::size_t n) {
  Impl& s = *impl_;
  if (s.closed) throw InputError(s.path.string(), "", "write after close");
  for (std::size_t i = 0; i < n; ++i) {
    if (e[i].t < 0 || e[i].t < s.last_t) {
      throw InputError(s.path.string(), "", "event " + std::to_string(i) + " of this chunk has t = " +
                                                std::to_string(e[i].t) + ", not after the previous event");
    }
    s.last_t = e[i].t;
    const std::uint8_t p = e[i].p > 0 ? 1 : 0;
    if (s.h5) {
      s.bt.push_back(e[i].t);
      s.bx.push_back(e[i].x);
      s.by.push_back(e[i].y);
      s.bp.push_back(p);
      if (s.bt.size() >= 4 * Impl::kChunk) s.flush();
    } else {
      char buf[64];
      const int len = std::snprintf(buf, sizeof(buf), "%lld.%09lld %u %u %u\n", static_cast<long long>(e[i].t / kNsPerS),
                                    static_cast<long long>(e[i].t % kNsPerS), e[i].x, e[i].y, p);
      s.line.append(buf, len);
      ++s.count;
      if (s.line.size() > (1 << 20)) s.flush();
    }
  }
}

void EventWriter::close() {
  Impl& s = *impl_;
  if (s.closed) return;
  s.flush();
  if (s.h5) {
    s.release();
  } else {
    s.txt.close();
    if (!s.txt) throw InputError(s.path.string(), "", "write failed");
  }
  fs::rename(s.tmp, s.path);
  s.closed = true;
}

std::uint64_t EventWriter::count() const { return impl_->count + impl_->bt.size(); }

std::vector<Event> read_all_events(const fs::path& file, int width, int height, const EventFileOptions& opt) {
  EventReader r(file, width, height, opt);
  std::vector<Event> all, chunk;
  while (r.read(chunk)) all.insert(all.end(), chunk.begin(), chunk.end());
  return all;
}

void write_events(const fs::path& file, const std::vector<Event>& events) {
  EventWriter w(file);
  w.write(events);
  w.close();
}

}  // namespace twist::io
