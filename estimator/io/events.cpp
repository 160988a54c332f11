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
struct EventReader::Impl {
  std::string name;
  int width = 0, height = 0;
  TimeNs last_t = -1;
  // txt
  std::unique_ptr<LineReader> txt;
  // h5
  hid_t file = -1;
  hid_t ds[4] = {-1, -1, -1, -1};
  hsize_t n = 0, pos = 0;
  std::vector<std::int64_t> bt;
  std::vector<std::uint16_t> bx, by;
  std::vector<std::uint8_t> bp;

  ~Impl() {
    if (file < 0) return;
    QuietHdf5 quiet(name);
    for (hid_t d : ds)
      if (d >= 0) H5Dclose(d);
    H5Fclose(file);
  }

  [[noreturn]] void fail_h5(const char* dataset, hsize_t index, const std::string& problem) const {
    throw InputError(name, std::string("/events/") + dataset + "[" + std::to_string(index) + "]", problem);
  }

  void open_h5() {
    QuietHdf5 quiet(name);
    file = H5Fopen(name.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) throw InputError(name, "", "not a readable HDF5 file");
    const hid_t ref_types[4] = {H5T_NATIVE_INT64, H5T_NATIVE_UINT16, H5T_NATIVE_UINT16, H5T_NATIVE_UINT8};
    for (int i = 0; i < 4; ++i) {
      const std::string path = std::string("/events/") + kNames[i];
      if (H5Lexists(file, "/events", H5P_DEFAULT) <= 0) throw InputError(name, "/events", "group /events is missing");
      if (H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0) throw InputError(name, path, "dataset is missing");
      ds[i] = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
      if (ds[i] < 0) throw InputError(name, path, "cannot open dataset");
      const hid_t type = H5Dget_type(ds[i]);
      const bool integer = H5Tget_class(type) == H5T_INTEGER;
      const size_t size = H5Tget_size(type);
      const H5T_sign_t sign = H5Tget_sign(type);
      H5Tclose(type);
      const bool want_signed = i == 0;
      if (!integer || size != H5Tget_size(ref_types[i]) || (sign == H5T_SGN_2) != want_signed) {
        throw InputError(name, path, std::string("wrong type, expected ") + (i == 0 ? "int64" : i == 3 ? "uint8" : "uint16"));
      }
      const hid_t space = H5Dget_space(ds[i]);
      if (H5Sget_simple_extent_ndims(space) != 1) {
        H5Sclose(space);
        throw InputError(name, path, "dataset must be one-dimensional");
      }
      hsize_t dim = 0;
      H5Sget_simple_extent_dims(space, &dim, nullptr);
      H5Sclose(space);
      if (i == 0) {
        n = dim;
      } else if (dim != n) {
        throw InputError(name, path, "has " + std::to_string(dim) + " entries but /events/t has " + std::to_string(n));
      }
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
      for (hid_t& d : ds) {
        if (d >= 0) H5Dclose(d);
        d = -1;
      }
      H5Fclose(file);
      file = -1;
    }
    const hsize_t had = n;
    open_h5();
    if (n != had) throw InputError(name, "", "the file changed while it was read");
    reads_since_open = 0;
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
    read_slab(3, H5T_NATIVE_UINT8, pos, cnt, bp);
    out.resize(cnt);
    for (hsize_t k = 0; k < cnt; ++k) {
      const hsize_t idx = pos + k;
      const TimeNs t = bt[k];
      if (t < 0) fail_h5("t", idx, "negative timestamp " + std::to_string(t));
      if (t < last_t) fail_h5("t", idx, "timestamp " + std::to_string(t) + " is before the previous one (" + std::to_string(last_t) + "): events must be sorted");
      if (width > 0 && bx[k] >= width) fail_h5("x", idx, "x = " + std::to_string(bx[k]) + " is outside the sensor (width " + std::to_string(width) + ")");
      if (height > 0 && by[k] >= height) fail_h5("y", idx, "y = " + std::to_string(by[k]) + " is outside the sensor (height " + std::to_string(height) + ")");
      if (bp[k] > 1) fail_h5("p", idx, "polarity " + std::to_string(bp[k]) + " is not 0 or 1");
      last_t = t;
      out[k] = {t, bx[k], by[k], static_cast<std::int8_t>(bp[k] ? 1 : -1)};
    }
    pos += cnt;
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

EventReader::EventReader(const fs::path& file, int width, int height) : impl_(std::make_unique<Impl>()) {
  impl_->name = file.string();
  impl_->width = width;
  impl_->height = height;
  if (!fs::exists(file)) throw InputError(impl_->name, "", "file does not exist");
  if (is_h5(file)) {
    impl_->open_h5();
  } else {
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

std::vector<Event> read_all_events(const fs::path& file, int width, int height) {
  EventReader r(file, width, height);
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
