// Options from YAML, in one place for every part (estimator, sim, generators).
//
// An options struct keeps its defaults in its member initialisers and declares its fields once,
// in a table: YAML key, member, unit, a one-line comment and a check. The table reads (over the
// values already in the struct, so a config names only what it changes), validates and prints
// (YAML with the comments, which reads back to the same values). Sections nest tables.
//
// Every error has one form, "file:line: key.path: problem", with key.path from the config's
// root: an unknown key (the known ones are listed), a wrong type (the expected type and the text
// read) or a bad value (the check and the value read).
//
// Time is an int64 nanosecond count whose key ends in _ns (DESIGN 1). It may be written as an
// integer (ns) or with a unit: 30ms, 0.5s, 250us, 40ns. A key "x_s" that the table knows as
// "x_ns" is reported as renamed.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <limits>
#include <optional>
#include <ostream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "twist/error.h"
#include "twist/types.h"

namespace twist::io {

// Shortest text that reads back as the same number (".nan", ".inf", "-.inf" as YAML writes them).
std::string number_text(double v);
std::string number_text(std::int64_t v);
std::string number_text(std::uint64_t v);

// A time value: an integer count of ns, or a decimal number with a unit ns, us, ms or s.
// False when the text is neither or is not a whole number of ns.
bool parse_time_ns(const std::string& text, TimeNs& out);

// "file:line: path: problem" (the line of `at`; none when it has no mark).
[[noreturn]] void fail(const std::string& file, const YAML::Node& at, const std::string& path,
                       const std::string& problem);
// A file as YAML; a syntax error is reported with its line.
YAML::Node load_yaml_file(const std::filesystem::path& file);

// The text of a node for messages: a scalar as written, anything else as flow YAML.
std::string node_text(const YAML::Node& n);

// A bound on a value: lo / hi, open or closed, either infinite. A floating value must also be
// finite when any bound is set (NaN fails every check).
struct Check {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool finite = false;  // no bound, but NaN and infinities fail
  bool any() const {
    return finite || lo > -std::numeric_limits<double>::infinity() || hi < std::numeric_limits<double>::infinity();
  }
  bool ok(double v) const;
  std::string text() const;  // "must be > 0", "must be in [0, 1)"
};
inline Check finite() {
  Check c;
  c.finite = true;
  return c;
}
inline Check gt(double x) { return {x, std::numeric_limits<double>::infinity(), true, false}; }
inline Check ge(double x) { return {x, std::numeric_limits<double>::infinity(), false, false}; }
inline Check le(double x) { return {-std::numeric_limits<double>::infinity(), x, false, false}; }
// in(a, b) is [a, b]; in(a, b, "()") or "(]" or "[)" for open ends.
Check in(double a, double b, const char* brackets = "[]");

// How a value of type T is read from YAML, written and checked.
template <class T, class = void>
struct Codec;

template <>
struct Codec<bool> {
  static bool read(const YAML::Node& n, bool& v) { return YAML::convert<bool>::decode(n, v); }
  static std::string text(bool v) { return v ? "true" : "false"; }
  static std::string type() { return "true or false"; }
  static double number(bool v) { return v ? 1.0 : 0.0; }
};

template <class T>
struct Codec<T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>>> {
  static bool read(const YAML::Node& n, T& v) { return n.IsScalar() && YAML::convert<T>::decode(n, v); }
  static std::string text(T v) {
    if constexpr (std::is_signed_v<T>) return number_text(static_cast<std::int64_t>(v));
    else return number_text(static_cast<std::uint64_t>(v));
  }
  static std::string type() { return std::is_signed_v<T> ? "an integer" : "a non-negative integer"; }
  static double number(T v) { return static_cast<double>(v); }
};

template <class T>
struct Codec<T, std::enable_if_t<std::is_floating_point_v<T>>> {
  static bool read(const YAML::Node& n, T& v) { return n.IsScalar() && YAML::convert<T>::decode(n, v); }
  static std::string text(T v) { return number_text(static_cast<double>(v)); }
  static std::string type() { return "a number"; }
  static double number(T v) { return static_cast<double>(v); }
};

template <>
struct Codec<std::string> {
  static bool read(const YAML::Node& n, std::string& v) { return n.IsScalar() && YAML::convert<std::string>::decode(n, v); }
  static std::string text(const std::string& v);  // quoted when plain YAML would not read it back
  static std::string type() { return "a string"; }
  static double number(const std::string&) { return 0.0; }
};

// A time option: int64 ns, written as an integer or with a unit.
struct TimeCodec {
  static bool read(const YAML::Node& n, TimeNs& v) { return n.IsScalar() && parse_time_ns(n.Scalar(), v); }
  static std::string text(TimeNs v) { return number_text(static_cast<std::int64_t>(v)); }
  static std::string type() { return "a time in ns (an integer, or with a unit: 30ms, 0.5s)"; }
  static double number(TimeNs v) { return static_cast<double>(v); }
};

// A fixed-size list of numbers, e.g. a 3-vector: [x, y, z].
template <class V, int N>
struct ArrayCodec {
  static bool read(const YAML::Node& n, V& v) {
    if (!n.IsSequence() || static_cast<int>(n.size()) != N) return false;
    for (int i = 0; i < N; ++i)
      if (!Codec<double>::read(n[static_cast<std::size_t>(i)], v[i])) return false;
    return true;
  }
  static std::string text(const V& v) {
    std::string s = "[";
    for (int i = 0; i < N; ++i) s += (i ? ", " : "") + number_text(static_cast<double>(v[i]));
    return s + "]";
  }
  static std::string type() { return "a list of " + std::to_string(N) + " numbers"; }
  static double number(const V&) { return 0.0; }
};

// A list of numbers of any length.
struct NumbersCodec {
  static bool read(const YAML::Node& n, std::vector<double>& v) {
    if (!n.IsSequence()) return false;
    v.assign(n.size(), 0.0);
    for (std::size_t i = 0; i < n.size(); ++i)
      if (!Codec<double>::read(n[i], v[i]) || !std::isfinite(v[i])) return false;
    return true;
  }
  static std::string text(const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + number_text(v[i]);
    return s + "]";
  }
  static std::string type() { return "a list of finite numbers"; }
  static double number(const std::vector<double>&) { return 0.0; }
};

// A rotation as a unit quaternion [x, y, z, w] (the order of sequence.yaml's q_xyzw); a norm
// off 1 by more than 1e-6 is refused (a typo, not rounding), a smaller error is normalised.
struct QuatCodec {
  static bool read(const YAML::Node& n, Quat& q) {
    Eigen::Vector4d v;
    if (!ArrayCodec<Eigen::Vector4d, 4>::read(n, v) || !v.allFinite() || std::abs(v.norm() - 1.0) > 1e-6) return false;
    q = Quat(v[3], v[0], v[1], v[2]).normalized();
    return true;
  }
  static std::string text(const Quat& q) { return ArrayCodec<Eigen::Vector4d, 4>::text(Eigen::Vector4d(q.x(), q.y(), q.z(), q.w())); }
  static std::string type() { return "a unit quaternion [x, y, z, w]"; }
  static double number(const Quat&) { return 0.0; }
};

template <class S>
class Fields;

// The table of a Pose: {q_xyzw: [x, y, z, w], t: [x, y, z]}, as sequence.yaml writes it.
const Fields<Pose>& pose_fields();

template <class S>
class Fields {
 public:
  // A value read by Codec<T> (or the codec given), checked when read and by check().
  template <class T, class C = Codec<T>>
  Fields& value(const char* key, T S::*m, const char* unit, const char* comment, Check check = {}) {
    Field f = make(key, unit, comment);
    f.read = [m, check](const YAML::Node& n, S& s, const std::string& file, const std::string& path) {
      T v{};
      if (!C::read(n, v)) fail(file, n, path, "expected " + C::type() + ", read '" + node_text(n) + "'");
      if (check.any() && !check.ok(C::number(v))) fail(file, n, path, check.text() + ", read " + node_text(n));
      s.*m = v;
    };
    f.problem = [m, check](const S& s) -> std::string {
      if (!check.any() || check.ok(C::number(s.*m))) return "";
      return check.text() + ", is " + C::text(s.*m);
    };
    f.text = [m](const S& s) { return C::text(s.*m); };
    fields_.push_back(std::move(f));
    return *this;
  }
  // A time in ns (the key ends in _ns).
  Fields& time(const char* key, TimeNs S::*m, const char* comment, Check check = {}) {
    return value<TimeNs, TimeCodec>(key, m, "ns", comment, check);
  }
  // One of a fixed set of names (an enum).
  template <class E>
  Fields& choice(const char* key, E S::*m, const std::vector<std::pair<const char*, E>>& names,
                 const char* comment) {
    std::vector<std::pair<std::string, E>> list(names.begin(), names.end());
    std::string all;
    for (const auto& [name, e] : list) all += (all.empty() ? "" : ", ") + name;
    Field f = make(key, "", std::string(comment) + " (" + all + ")");
    f.read = [m, list, all](const YAML::Node& n, S& s, const std::string& file, const std::string& path) {
      std::string v;
      if (!Codec<std::string>::read(n, v)) fail(file, n, path, "expected one of " + all + ", read '" + node_text(n) + "'");
      for (const auto& [name, e] : list) {
        if (name == v) {
          s.*m = e;
          return;
        }
      }
      fail(file, n, path, "must be one of " + all + ", read '" + v + "'");
    };
    f.problem = [](const S&) { return std::string(); };
    f.text = [m, list](const S& s) {
      for (const auto& [name, e] : list)
        if (e == s.*m) return name;
      return std::string("?");
    };
    fields_.push_back(std::move(f));
    return *this;
  }
  // A nested section: the member's own table under `key`.
  template <class C>
  Fields& section(const char* key, C S::*m, const Fields<C>& table, const char* comment) {
    return nest<C>(key, table, comment, [m](S& s) -> C& { return s.*m; }, [m](const S& s) -> const C& { return s.*m; });
  }
  // A section that groups fields of this same struct under `key` (e.g. pipeline: of the estimator).
  Fields& section(const char* key, const Fields<S>& table, const char* comment) {
    return nest<S>(key, table, comment, [](S& s) -> S& { return s; }, [](const S& s) -> const S& { return s; });
  }
  // A section held in a std::optional: reading it starts from C's defaults (or its preset);
  // printing writes effective(s), the values in use whether or not the section was given.
  template <class C>
  Fields& optional_section(const char* key, std::optional<C> S::*m, const Fields<C>& table,
                           C (*effective)(const S&), const char* comment) {
    return nest<C>(
        key, table, comment,
        [m](S& s) -> C& {
          if (!(s.*m)) (s.*m).emplace();
          return *(s.*m);
        },
        [effective](const S& s) { return effective(s); });
  }
  // A list of structs under `key`, each element read over element() with `table` (path key[i]).
  template <class E>
  Fields& list(const char* key, std::vector<E> S::*m, const Fields<E>& table, std::function<E()> element, const char* comment) {
    Field f = make(key, "", comment);
    const Fields<E>* t = &table;
    f.read = [m, t, element](const YAML::Node& n, S& s, const std::string& file, const std::string& path) {
      if (!n.IsSequence()) fail(file, n, path, "expected a list, read '" + node_text(n) + "'");
      std::vector<E> out;
      for (std::size_t i = 0; i < n.size(); ++i) {
        out.push_back(element());
        t->read(n[i], out.back(), file, path + "[" + std::to_string(i) + "]");
      }
      s.*m = std::move(out);
    };
    f.nested = [m, t](const S& s, const std::string& path) {
      for (std::size_t i = 0; i < (s.*m).size(); ++i)
        if (std::string e = t->problem((s.*m)[i], path + "[" + std::to_string(i) + "]"); !e.empty()) return e;
      return std::string();
    };
    f.print = [m, t](std::ostream& os, const S& s, int indent) {
      for (const auto& e : s.*m) os << std::string(static_cast<std::size_t>(indent), ' ') << "- " << t->flow(e) << "\n";
    };
    f.flow = [m, t](const S& s) {
      std::string out = "[";
      for (const auto& e : s.*m) out += (out.size() > 1 ? ", " : "") + t->flow(e);
      return out + "]";
    };
    f.empty_list = [m](const S& s) { return (s.*m).empty(); };
    fields_.push_back(std::move(f));
    return *this;
  }
  // The fields of member `m`'s table at this level, as if they were S's own (a manifest entry
  // is a name beside the generator's keys).
  template <class C>
  Fields& include(C S::*m, const Fields<C>& table) {
    for (const auto& g : table.fields_) {
      Field f = make(g.key, g.unit, g.comment);
      if (g.read) f.read = [m, r = g.read](const YAML::Node& n, S& s, const std::string& file, const std::string& p) { r(n, s.*m, file, p); };
      if (g.problem) f.problem = [m, r = g.problem](const S& s) { return r(s.*m); };
      if (g.text) f.text = [m, r = g.text](const S& s) { return r(s.*m); };
      if (g.nested) f.nested = [m, r = g.nested](const S& s, const std::string& p) { return r(s.*m, p); };
      if (g.print) f.print = [m, r = g.print](std::ostream& os, const S& s, int i) { r(os, s.*m, i); };
      if (g.flow) f.flow = [m, r = g.flow](const S& s) { return r(s.*m); };
      if (g.empty_list) f.empty_list = [m, r = g.empty_list](const S& s) { return r(s.*m); };
      fields_.push_back(std::move(f));
    }
    for (const auto& r : table.rules_)
      rules_.push_back({r.key, [m, ok = r.ok](const S& s) { return ok(s.*m); }, r.problem});
    for (const auto& r : table.renamed_) renamed_.push_back(r);
    return *this;
  }
  // `key: NAME` starts from the named preset, wherever the key is written, so that the other
  // keys of the map override it. Not printed: the printed values are the effective ones.
  Fields& preset(const char* key, std::vector<std::pair<const char*, S (*)()>> presets) {
    preset_key_ = key;
    presets_.assign(presets.begin(), presets.end());
    return *this;
  }
  // Keys that must be present (a data file's, e.g. sequence.yaml's camera.fx): a missing one
  // is an error at the map.
  Fields& required(std::initializer_list<const char*> keys) {
    required_.insert(required_.end(), keys.begin(), keys.end());
    return *this;
  }
  // A key whose value is not read (free-form, e.g. sequence.yaml's generator:).
  Fields& ignored(const char* key, const char* comment) {
    Field f = make(key, "", comment);
    f.read = [](const YAML::Node&, S&, const std::string&, const std::string&) {};
    f.problem = [](const S&) { return std::string(); };
    f.text = [](const S&) { return std::string("{}"); };
    fields_.push_back(std::move(f));
    return *this;
  }
  // A check across fields, reported at `key` (e.g. min <= max).
  Fields& rule(const char* key, std::function<bool(const S&)> ok, std::string problem) {
    rules_.push_back({key, std::move(ok), std::move(problem)});
    return *this;
  }
  // A key that is no longer read: its use is an error that says what to write instead.
  Fields& renamed(const char* old_key, std::string hint) {
    renamed_.emplace_back(old_key, std::move(hint));
    return *this;
  }

  // Reads the keys present in `node` over the values in `s`; throws InputError (see above).
  // `path` is the node's key path from the root ("" at the root).
  void read(const YAML::Node& node, S& s, const std::string& file, const std::string& path) const {
    if ((!node || node.IsNull()) && required_.empty()) return;
    if (!node.IsMap()) fail(file, node, path.empty() ? "<root>" : path, "expected a map of options");
    if (!preset_key_.empty()) apply_preset(node, s, file, path);
    for (const auto& kv : node) {
      const std::string key = kv.first.Scalar();
      if (key == preset_key_) continue;
      const std::string p = join(path, key);
      const Field* f = find(key);
      if (!f) fail(file, kv.first, p, unknown(key));
      f->read(kv.second, s, file, p);
    }
    for (const auto& k : required_)
      if (!node[k]) fail(file, node, join(path, k), "missing required key '" + k + "'");
    for (const auto& r : rules_)
      if (!r.ok(s)) fail(file, node[r.key] ? node[r.key] : node, join(path, r.key), r.problem);
  }
  // The first problem of `s` as "key.path: problem"; empty when usable.
  std::string problem(const S& s, const std::string& path) const {
    for (const auto& f : fields_) {
      if (f.nested) {
        if (std::string e = f.nested(s, join(path, f.key)); !e.empty()) return e;
      } else if (std::string e = f.problem(s); !e.empty()) {
        return join(path, f.key) + ": " + e;
      }
    }
    for (const auto& r : rules_)
      if (!r.ok(s)) return join(path, r.key) + ": " + r.problem;
    return "";
  }
  // YAML of `s` with the comments, indented by `indent` spaces; read() gives back `s`.
  void print(std::ostream& os, const S& s, int indent = 0) const {
    const std::string pad(static_cast<std::size_t>(indent), ' ');
    for (const auto& f : fields_) {
      const std::string c = f.unit.empty() ? f.comment : f.comment + " [" + f.unit + "]";
      if (f.empty_list && f.empty_list(s)) {
        os << pad << f.key << ": []" << (c.empty() ? "" : "  # " + c) << "\n";
      } else if (f.nested) {
        os << pad << f.key << ":" << (c.empty() ? "" : "  # " + c) << "\n";
        f.print(os, s, indent + 2);
      } else {
        os << pad << f.key << ": " << f.text(s) << (c.empty() ? "" : "  # " + c) << "\n";
      }
    }
  }
  // The same on one line, as a YAML flow map: {key: value, section: {...}}.
  std::string flow(const S& s) const {
    std::string out = "{";
    for (const auto& f : fields_) {
      out += (out.size() > 1 ? ", " : "") + f.key + ": ";
      out += f.nested ? f.flow(s) : f.text(s);
    }
    return out + "}";
  }
  std::vector<std::string> keys() const {
    std::vector<std::string> k;
    if (!preset_key_.empty()) k.push_back(preset_key_);
    for (const auto& f : fields_) k.push_back(f.key);
    return k;
  }

 private:
  struct Field {
    std::string key, unit, comment;
    std::function<void(const YAML::Node&, S&, const std::string&, const std::string&)> read;
    std::function<std::string(const S&)> problem;
    std::function<std::string(const S&)> text;
    std::function<std::string(const S&, const std::string&)> nested;  // set for sections
    std::function<void(std::ostream&, const S&, int)> print;         // sections
    std::function<std::string(const S&)> flow;                        // sections
    std::function<bool(const S&)> empty_list;                         // lists
  };
  struct Rule {
    std::string key;
    std::function<bool(const S&)> ok;
    std::string problem;
  };

  static Field make(std::string key, std::string unit, std::string comment) {
    Field f;
    f.key = std::move(key);
    f.unit = std::move(unit);
    f.comment = std::move(comment);
    return f;
  }
  template <class C, class Get, class CGet>
  Fields& nest(const char* key, const Fields<C>& table, const char* comment, Get get, CGet cget) {
    Field f = make(key, "", comment);
    const Fields<C>* t = &table;  // tables are static: they outlive every use
    f.read = [t, get](const YAML::Node& n, S& s, const std::string& file, const std::string& path) {
      t->read(n, get(s), file, path);
    };
    f.nested = [t, cget](const S& s, const std::string& path) { return t->problem(cget(s), path); };
    f.print = [t, cget](std::ostream& os, const S& s, int indent) { t->print(os, cget(s), indent); };
    f.flow = [t, cget](const S& s) { return t->flow(cget(s)); };
    fields_.push_back(std::move(f));
    return *this;
  }
  const Field* find(const std::string& key) const {
    for (const auto& f : fields_)
      if (f.key == key) return &f;
    return nullptr;
  }
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  std::string unknown(const std::string& key) const;
  void apply_preset(const YAML::Node& node, S& s, const std::string& file, const std::string& path) const {
    const YAML::Node p = node[preset_key_];
    if (!p) return;
    std::string names;
    for (const auto& [name, make_preset] : presets_) {
      names += (names.empty() ? "" : ", ") + std::string(name);
      if (p.IsScalar() && p.Scalar() == name) {
        s = make_preset();
        return;
      }
    }
    fail(file, p, join(path, preset_key_), "must be one of " + names + ", read '" + node_text(p) + "'");
  }
  template <class>
  friend class Fields;

  std::vector<Field> fields_;
  std::vector<std::string> required_;
  std::string preset_key_;
  std::vector<std::pair<const char*, S (*)()>> presets_;
  std::vector<Rule> rules_;
  std::vector<std::pair<std::string, std::string>> renamed_;
};

// What to say about an unknown key: renamed (an old *_s key of a *_ns time, or a key the table
// declares renamed) or unknown, with the known keys.
std::string unknown_key_problem(const std::string& key, const std::vector<std::string>& known,
                                const std::vector<std::pair<std::string, std::string>>& renamed);

template <class S>
std::string Fields<S>::unknown(const std::string& key) const {
  return unknown_key_problem(key, keys(), renamed_);
}

// The defaults of S with the keys of `node` read over them.
template <class S>
S read_options(const Fields<S>& table, const YAML::Node& node, const std::string& file, const std::string& path) {
  S s;
  table.read(node, s, file, path);
  return s;
}

// Reads `file` over `s` with `table`; an empty file changes nothing.
template <class S>
void read_options_file(const Fields<S>& table, const std::filesystem::path& file, S& s) {
  table.read(load_yaml_file(file), s, file.string(), "");
}

// Throws InputError("options", "", "path.key: problem") when `s` is not usable (for options
// made in code; those read from YAML were checked where they were read).
template <class S>
void check_options(const Fields<S>& table, const S& s, const std::string& path) {
  if (std::string e = table.problem(s, path); !e.empty()) throw InputError("options", "", e);
}
}  // namespace twist::io
