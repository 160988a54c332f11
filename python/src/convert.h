// Conversions between Python objects and twist's types for the bindings (module _twist).
//
// numpy is imported only when an array is made or read (pybind11 imports it at first use), so
// that `import twist` works in an interpreter without numpy.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>  // in every unit (type casters must agree)
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "twist/calibration.h"
#include "twist/est/pipeline.h"
#include "twist/types.h"

namespace twist::py {

namespace pyb = pybind11;

// A Python value as a YAML tree: dict -> map (str keys), list / tuple -> sequence, bool, int,
// float, str, None -> scalars; numpy arrays and scalars by their tolist(). `path` names the value
// in the TypeError for anything else ("config.events.sae: a set cannot be written as YAML").
YAML::Node yaml_of(const pyb::handle& value, const std::string& path);

// A YAML tree as Python values: maps -> dict, sequences -> list, scalars -> bool, int, float or
// str (the first that reads the whole text), null -> None.
pyb::object python_of(const YAML::Node& node);

// sequence.yaml's contents as a dict with its keys (T_B_S as {q_xyzw: [4], t: [3]}, an unknown
// Doppler noise left out as the file leaves it).
pyb::dict dict_of(const SequenceInfo& info);
pyb::dict dict_of(const CameraCalibration& camera);
pyb::dict dict_of(const RadarCalibration& radar);
// The reverse, with sequence.yaml's checks (InputError "name: camera.fx: must be > 0, read 0").
SequenceInfo info_of(const pyb::handle& dict, const std::string& name);
CameraCalibration camera_of(const pyb::handle& dict, const std::string& name);

// The estimator's options: None (defaults), a YAML file path (str or os.PathLike) or a dict of
// the same keys, read by the same table (InputError "config: events.sae.window_ns: ...").
est::EstimatorOptions estimator_options(const pyb::handle& config);

// Whether `o` is a str or an os.PathLike; its text.
bool is_path(const pyb::handle& o);
std::string path_text(const pyb::handle& o);

// numpy arrays of values (copied).
pyb::array_t<std::int64_t> array_of(const std::vector<std::int64_t>& v);
pyb::array_t<double> array_of(const std::vector<double>& v);
// rows x 3 and rows x n x n.
pyb::array_t<double> rows3(const std::vector<Vec3>& v);
template <int N>
pyb::array_t<double> matrices(const std::vector<Eigen::Matrix<double, N, N>>& m) {
  pyb::array_t<double> a({static_cast<pyb::ssize_t>(m.size()), static_cast<pyb::ssize_t>(N), static_cast<pyb::ssize_t>(N)});
  auto r = a.mutable_unchecked<3>();
  for (std::size_t k = 0; k < m.size(); ++k)
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) r(static_cast<pyb::ssize_t>(k), i, j) = m[k](i, j);
  return a;
}

// A 1-D array of `n` values of type T from any array-like, refusing a wrong length or a cast
// that loses information (float to int, negative to unsigned, out of range): "what: problem".
template <class T>
std::vector<T> column(const pyb::handle& a, const std::string& what, pyb::ssize_t n = -1);

// The front-ends' rows (front_linear.csv / front_angular.csv) as a dict of columns:
// t_ns, the value's three columns under `names`, cov (N, 3, 3).
pyb::dict vector_rows(const std::vector<VectorEstimate>& rows, const char* const names[3]);

}  // namespace twist::py
