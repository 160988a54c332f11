// Reading option structs from YAML with errors that name the file, the line and the key.
// Private to twist_sim.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "twist/error.h"
#include "twist/io/options.h"
#include "twist/types.h"

namespace twist::sim::detail {

class YamlFields {
 public:
  explicit YamlFields(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const YAML::Node& n, const std::string& problem) const {
    const auto mark = n.Mark();
    if (mark.line >= 0) throw InputError(file_, static_cast<long>(mark.line) + 1, problem);
    throw InputError(file_, "", problem);
  }

  void require_map(const YAML::Node& n, const std::string& where) const {
    if (!n.IsMap()) fail(n, where + " must be a map");
  }

  void allow(const YAML::Node& n, const std::string& where, std::initializer_list<const char*> keys) const {
    require_map(n, where);
    std::set<std::string> ok(keys.begin(), keys.end());
    for (const auto& kv : n) {
      const auto k = kv.first.as<std::string>();
      if (!ok.count(k)) fail(kv.first, "unknown key '" + k + "' in " + where);
    }
  }

  template <class T>
  bool get(const YAML::Node& n, const char* key, const std::string& where, T* out) const {
    const YAML::Node c = n[key];
    if (!c) return false;
    try {
      *out = c.as<T>();
    } catch (const YAML::Exception&) {
      fail(c, where + "." + key + " has the wrong type");
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(*out)) fail(c, where + "." + key + " must be finite");
    }
    return true;
  }

  bool vec3(const YAML::Node& n, const char* key, const std::string& where, Vec3* out) const {
    const YAML::Node c = n[key];
    if (!c) return false;
    const auto v = numbers(c, 3, where + "." + key);
    *out = Vec3(v[0], v[1], v[2]);
    return true;
  }

  // {q_xyzw: [x, y, z, w], t: [x, y, z]} as in sequence.yaml.
  bool pose(const YAML::Node& n, const char* key, const std::string& where, Pose* out) const {
    const YAML::Node c = n[key];
    if (!c) return false;
    const std::string w = where + "." + key;
    allow(c, w, {"q_xyzw", "t"});
    if (c["q_xyzw"]) {
      const auto q = numbers(c["q_xyzw"], 4, w + ".q_xyzw");
      Quat qq(q[3], q[0], q[1], q[2]);
      const double norm = qq.norm();
      if (std::abs(norm - 1.0) > 1e-6)
        fail(c["q_xyzw"], w + ".q_xyzw is not a unit quaternion (norm " + std::to_string(norm) + ")");
      out->q = qq.normalized();
    }
    if (c["t"]) {
      const auto t = numbers(c["t"], 3, w + ".t");
      out->t = Vec3(t[0], t[1], t[2]);
    }
    return true;
  }

  std::vector<double> numbers(const YAML::Node& c, std::size_t size, const std::string& what) const {
    if (!c.IsSequence() || c.size() != size)
      fail(c, what + " must be a list of " + std::to_string(size) + " numbers");
    std::vector<double> v;
    for (const auto& e : c) {
      double x = 0;
      try {
        x = e.as<double>();
      } catch (const YAML::Exception&) {
        fail(e, what + " must hold numbers");
      }
      if (!std::isfinite(x)) fail(e, what + " must hold finite numbers");
      v.push_back(x);
    }
    return v;
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

// Shortest round-trip text of a double, for printing options (the toolkit's one helper).
using io::number_text;
inline std::string num(double v) { return number_text(v); }

// A YAML double-quoted scalar (paths and names may hold ':' or '#').
inline std::string quoted(const std::string& v) {
  std::string out = "\"";
  for (char c : v) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

inline std::string vec_text(const Vec3& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

inline std::string pose_text(const Pose& p) {
  return "{q_xyzw: [" + num(p.q.x()) + ", " + num(p.q.y()) + ", " + num(p.q.z()) + ", " + num(p.q.w()) +
         "], t: " + vec_text(p.t) + "}";
}

// A flat options map read key by key: each field's value as T, its line kept so that a check
// made after reading (on the whole struct) can still point at the offending key.
struct Problem {
  std::string field;  // empty: valid
  std::string what;
};

template <typename T>
T read_field(const YAML::Node& n, const std::string& key, const std::string& source) {
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(source, n.Mark().line + 1,
                     key + ": cannot read '" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "' as " +
                         (std::is_same<T, bool>::value ? "true/false" : "a number"));
  }
}

using KeyLines = std::vector<std::pair<std::string, int>>;  // key -> line

// Throws for a problem found after reading, at the line of its key (else of the map).
inline void throw_if(const Problem& p, const std::string& source, const YAML::Node& node, const KeyLines& lines) {
  if (p.field.empty()) return;
  int line = node.Mark().line + 1;
  for (const auto& kl : lines) {
    if (kl.first == p.field) line = kl.second;
  }
  throw InputError(source, line, p.field + ": " + p.what);
}

}  // namespace twist::sim::detail
