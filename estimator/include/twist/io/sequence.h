// Readers and writers for every file of a sequence and an estimate (DESIGN section 4).
// Every reader validates as it reads and throws twist::InputError naming the file, the line
// (1-based) or HDF5 dataset and index, and the problem. A reader never drops data silently.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "twist/calibration.h"
#include "twist/io/options_fwd.h"
#include "twist/types.h"

namespace twist::io {

namespace fs = std::filesystem;

// --- sequence.yaml --------------------------------------------------------------------------
SequenceInfo read_sequence_info(const fs::path& file);
// The same from a YAML tree made in code (the Python bindings' dicts), with the same checks;
// `name` stands for the file in messages ("name: camera.fx: must be > 0, read 0").
SequenceInfo read_sequence_info(const YAML::Node& root, const std::string& name);
void write_sequence_info(const fs::path& file, const SequenceInfo& info);

// --- radar.csv: t_ns,radar,x,y,z,doppler,snr_db ---------------------------------------------
// Rows of one scan share t_ns and radar; scans come out in file order, which must be sorted by
// t_ns. `radars` is the number of radars sequence.yaml defines (indices 0..radars-1). A 2-D
// radar's rows must have z = 0.
std::vector<RadarScan> read_radar_csv(const fs::path& file, const std::vector<RadarCalibration>& radars);
void write_radar_csv(const fs::path& file, const std::vector<RadarScan>& scans);

// radar.csv scan by scan, in the order read_radar_csv gives them; memory for one instant's
// scans, so a recording of any length can stream.
class RadarReader {
 public:
  RadarReader(const fs::path& file, std::vector<RadarCalibration> radars);
  ~RadarReader();
  RadarReader(RadarReader&&) noexcept;
  RadarReader& operator=(RadarReader&&) noexcept;
  // The next scan; false when none is left. Throws InputError as read_radar_csv.
  bool read(RadarScan& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Which velocity a table of VectorEstimate rows holds: it names the value columns (vx,vy,vz in
// front_linear.csv, wx,wy,wz in front_angular.csv).
enum class VectorKind { kLinear, kAngular };

// Any table of this file written row by row as the rows are produced (a radar.csv row is a
// whole scan): the file is FILE.partial until close() renames it, so a reader never sees half
// a table under FILE. Rows must come in time order (what the readers check). Row is one of
// RadarScan, ImuSample, GroundTruthSample, VectorEstimate, TwistSample or StampedPose (TUM).
// `kind` picks the header of a VectorEstimate table; other rows ignore it.
template <class Row>
class TableWriter {
 public:
  explicit TableWriter(const fs::path& file, VectorKind kind = VectorKind::kLinear);
  ~TableWriter();
  void write(const Row& row);
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// --- imu.csv: t_ns,wx,wy,wz,ax,ay,az ----------------------------------------------------------
std::vector<ImuSample> read_imu_csv(const fs::path& file);

// imu.csv sample by sample, as read_imu_csv gives them (a recording of any length streams).
class ImuReader {
 public:
  explicit ImuReader(const fs::path& file);
  ~ImuReader();
  ImuReader(ImuReader&&) noexcept;
  ImuReader& operator=(ImuReader&&) noexcept;
  // The next sample; false when none is left. Throws InputError as read_imu_csv.
  bool read(ImuSample& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
void write_imu_csv(const fs::path& file, const std::vector<ImuSample>& imu);

// --- groundtruth.csv: t_ns,px,py,pz,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz ------------------------------
std::vector<GroundTruthSample> read_groundtruth_csv(const fs::path& file);
void write_groundtruth_csv(const fs::path& file, const std::vector<GroundTruthSample>& gt);

// --- TUM trajectories: t px py pz qx qy qz qw (t in seconds) ---------------------------------
std::vector<StampedPose> read_tum(const fs::path& file);
void write_tum(const fs::path& file, const std::vector<StampedPose>& poses);

// --- front_linear.csv: t_ns,vx,vy,vz,cxx,cxy,cxz,cyy,cyz,czz --------------------------------
// --- front_angular.csv: t_ns,wx,wy,wz,cxx,cxy,cxz,cyy,cyz,czz --------------------------------
// NaN marks an unobservable component (e.g. vz of a 2-D radar) and is allowed here. An angular
// table is also read under the older header t_ns,vx,vy,vz,... (files written before the columns
// were named w); the numbers are the same.
std::vector<VectorEstimate> read_vector_estimates(const fs::path& file, VectorKind kind = VectorKind::kLinear);
void write_vector_estimates(const fs::path& file, const std::vector<VectorEstimate>& est,
                            VectorKind kind = VectorKind::kLinear);

// --- twist.csv: t_ns,vx,vy,vz,wx,wy,wz,cvxvx,cvxvy,...,cwzwz ----------------------------------
// v_B, w_B (NaN where unobservable) and the upper triangle of their 6x6 covariance, row by row
// (21 columns; NaN where unknown). A file with the first 7 columns only (written before the
// covariance) is read with a NaN covariance.
std::vector<TwistSample> read_twist_csv(const fs::path& file);
void write_twist_csv(const fs::path& file, const std::vector<TwistSample>& twist);

// --- a sequence folder ------------------------------------------------------------------------
// Which parts a sequence holds; any may be missing.
struct SequencePaths {
  fs::path dir;
  fs::path yaml;          // sequence.yaml (required)
  fs::path events;        // events.h5 or events.txt, empty if none
  fs::path radar;         // radar.csv, empty if none
  fs::path imu;           // imu.csv, empty if none
  fs::path groundtruth;   // groundtruth.csv, empty if none
};
SequencePaths find_sequence(const fs::path& dir);

// --- an estimate folder -----------------------------------------------------------------------
struct Estimate {
  std::optional<std::vector<VectorEstimate>> front_linear;
  std::optional<std::vector<VectorEstimate>> front_angular;
  std::optional<std::vector<TwistSample>> twist;
  std::optional<std::vector<StampedPose>> trajectory;
};
Estimate read_estimate(const fs::path& dir);

}  // namespace twist::io
