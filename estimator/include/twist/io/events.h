// Event streams: events.h5 (HDF5 group /events: t int64 ns, x uint16, y uint16, p uint8 0/1)
// and events.txt (the Event Camera Dataset's "t x y p", t in seconds). Both are read and written
// in chunks, so that a file of any length needs memory for one chunk only.
//
// The reader also takes the HDF5 layouts of public datasets (t in microseconds there):
//  - DSEC: /events/{t,x,y,p} (t uint32 us, relative to the int64 us scalar /t_offset), and
//    /ms_to_idx (index of the first event at or after each millisecond of t);
//  - M3ED: /prophesee/left/{t,x,y,p} and /prophesee/right/... (t int64 or uint64 us), each with
//    ms_map_idx (as DSEC's ms_to_idx).
// Times come out as int64 ns: t_ns = (t + t_offset) * 1000. Polarity 0/1 as in events.h5.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "twist/types.h"

namespace twist::io {

namespace fs = std::filesystem;

// The layout of an HDF5 event file.
enum class EventsFormat { kAuto, kTwist, kDsec, kM3ed };
// Which camera of an M3ED file: the group /prophesee/left or /prophesee/right.
enum class EventCamera { kLeft, kRight };

struct EventFileOptions {
  EventsFormat format = EventsFormat::kAuto;  // auto: M3ED when /prophesee is there, DSEC when
                                              // /t_offset or /ms_to_idx is beside /events, else twist
  EventCamera camera = EventCamera::kLeft;    // M3ED: the camera group read
};

class EventReader {
 public:
  // Opens events.h5 or events.txt (by extension). width / height > 0 check pixel bounds.
  // Throws twist::InputError when the file is missing or malformed, or (HDF5) when its layout
  // is not `opt.format` (with auto: none of the known ones; the error lists what the file holds).
  EventReader(const fs::path& file, int width = 0, int height = 0, const EventFileOptions& opt = {});
  ~EventReader();
  EventReader(EventReader&&) noexcept;
  EventReader& operator=(EventReader&&) noexcept;

  // Replaces `out` with the next up to `max` events; returns false when none are left.
  // Validates every event (sorted, non-negative t, pixel in the sensor, polarity 0/1) and
  // throws twist::InputError naming the file and the line (txt) or dataset and index (h5).
  bool read(std::vector<Event>& out, std::size_t max = 1 << 20);

  // Number of events in the file when known without reading it (HDF5), else -1.
  std::int64_t size() const;
  // The layout read: kTwist for events.txt and the project's events.h5, else kDsec or kM3ed.
  EventsFormat format() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class EventWriter {
 public:
  // Writes to FILE.partial; close() validates and renames to FILE (see AtomicWriter).
  explicit EventWriter(const fs::path& file);
  ~EventWriter();
  EventWriter(EventWriter&&) noexcept;
  EventWriter& operator=(EventWriter&&) noexcept;

  // Appends events; they must continue the time order.
  void write(const Event* e, std::size_t n);
  void write(const std::vector<Event>& e) { write(e.data(), e.size()); }
  void close();
  std::uint64_t count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Convenience for small files and tests: the whole stream at once.
std::vector<Event> read_all_events(const fs::path& file, int width = 0, int height = 0,
                                   const EventFileOptions& opt = {});
void write_events(const fs::path& file, const std::vector<Event>& events);

}  // namespace twist::io
