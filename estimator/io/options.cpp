#include "twist/io/options.h"

#include <charconv>
#include <cmath>
#include <fstream>

#include "twist/error.h"

namespace twist::io {

std::string number_text(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string number_text(std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string number_text(std::uint64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

namespace {

// The unit's power of ten in ns, removed from the end of `s`; 0 (ns) when there is none.
int take_unit(std::string& s) {
  static const std::pair<const char*, int> units[] = {{"ns", 0}, {"us", 3}, {"ms", 6}, {"s", 9}};
  for (const auto& [name, p] : units) {
    const std::size_t n = std::char_traits<char>::length(name);
    if (s.size() > n && s.compare(s.size() - n, n, name) == 0) {
      s.resize(s.size() - n);
      while (!s.empty() && s.back() == ' ') s.pop_back();
      return p;
    }
  }
  return 0;
}

}  // namespace

__extension__ typedef __int128 Wide;  // 30 decimal digits and a unit's power of ten

// Exact decimal arithmetic: "0.03s" is 30000000 ns, never a rounded product of doubles.
bool parse_time_ns(const std::string& text, TimeNs& out) {
  std::string s = text;
  const int unit = take_unit(s);
  std::size_t i = 0;
  bool neg = false;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) neg = s[i++] == '-';
  Wide m = 0;
  int digits = 0, exp10 = unit;
  bool frac = false;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '.' && !frac) {
      frac = true;
      continue;
    }
    if (c < '0' || c > '9') break;
    if (++digits > 30) return false;
    m = m * 10 + (c - '0');
    if (frac) --exp10;
  }
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    std::size_t j = i + 1;
    if (j < s.size() && s[j] == '+') ++j;
    int e = 0;
    const auto r = std::from_chars(s.data() + j, s.data() + s.size(), e);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size() || e < -40 || e > 40) return false;
    exp10 += e;
  } else if (i != s.size()) {
    return false;
  }
  for (; exp10 < 0; ++exp10) {
    if (m % 10 != 0) return false;  // not a whole number of ns
    m /= 10;
  }
  for (; exp10 > 0; --exp10) {
    m *= 10;
    if (m > static_cast<Wide>(std::numeric_limits<TimeNs>::max())) return false;
  }
  if (m > static_cast<Wide>(std::numeric_limits<TimeNs>::max())) return false;
  out = static_cast<TimeNs>(neg ? -m : m);
  return true;
}

void fail(const std::string& file, const YAML::Node& at, const std::string& path, const std::string& problem) {
  const int line = at.IsDefined() ? at.Mark().line : -1;
  const std::string p = path + ": " + problem;
  if (line < 0) throw InputError(file, "", p);
  throw InputError(file, static_cast<long>(line) + 1, p);
}

YAML::Node load_yaml_file(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) throw InputError(file.string(), "", "file does not exist");
  std::ifstream in(file);
  if (!in) throw InputError(file.string(), "", "cannot open the file");
  try {
    return YAML::Load(in);
  } catch (const YAML::ParserException& e) {
    throw InputError(file.string(), static_cast<long>(e.mark.line) + 1, "YAML syntax error: " + e.msg);
  }
}

std::string node_text(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "";
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

Check in(double a, double b, const char* brackets) {
  const std::string br = brackets;
  return {a, b, br.size() == 2 && br[0] == '(', br.size() == 2 && br[1] == ')'};
}

bool Check::ok(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

namespace {

// A bound as people write it: 100000, not 1e+05.
std::string bound_text(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return number_text(static_cast<std::int64_t>(v));
  return number_text(v);
}

}  // namespace

std::string Check::text() const {
  const bool has_lo = lo > -std::numeric_limits<double>::infinity();
  const bool has_hi = hi < std::numeric_limits<double>::infinity();
  if (has_lo && has_hi)
    return std::string("must be in ") + (lo_open ? "(" : "[") + bound_text(lo) + ", " + bound_text(hi) +
           (hi_open ? ")" : "]");
  if (has_lo) return std::string("must be ") + (lo_open ? "> " : ">= ") + bound_text(lo);
  if (has_hi) return std::string("must be ") + (hi_open ? "< " : "<= ") + bound_text(hi);
  return "must be finite";
}

std::string Codec<std::string>::text(const std::string& v) {
  YAML::Emitter e;
  e << v;
  return e.c_str();
}

std::string unknown_key_problem(const std::string& key, const std::vector<std::string>& known,
                                const std::vector<std::pair<std::string, std::string>>& renamed) {
  for (const auto& [old_key, hint] : renamed)
    if (old_key == key) return "renamed: " + hint;
  if (key.size() > 2 && key.compare(key.size() - 2, 2, "_s") == 0) {
    const std::string ns = key.substr(0, key.size() - 2) + "_ns";
    for (const auto& k : known)
      if (k == ns) return "renamed: use " + ns + " (nanoseconds, or e.g. 30ms)";
  }
  std::string list;
  for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
  return "unknown key (known: " + list + ")";
}

const Fields<Pose>& pose_fields() {
  static const Fields<Pose> f = Fields<Pose>()
      .value<Quat, QuatCodec>("q_xyzw", &Pose::q, "", "rotation, unit quaternion [x, y, z, w]")
      .value<Vec3, ArrayCodec<Vec3, 3>>("t", &Pose::t, "m", "translation")
      .rule("q_xyzw", [](const Pose& p) { return p.q.coeffs().allFinite() && std::abs(p.q.norm() - 1.0) <= 1e-6; },
            "must be a unit quaternion")
      .rule("t", [](const Pose& p) { return p.t.allFinite(); }, "must be finite");
  return f;
}

}  // namespace twist::io
