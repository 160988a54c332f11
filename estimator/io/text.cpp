#include "twist/io/text.h"
#include "twist/io/options.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace twist::io {

LineReader::LineReader(fs::path file, char sep)
    : path_(std::move(file)), name_(path_.string()), sep_(sep) {
  if (!fs::exists(path_)) throw InputError(name_, "", "file does not exist");
  in_.open(path_);
  if (!in_) throw InputError(name_, "", "cannot open file");
}

bool LineReader::next() {
  while (std::getline(in_, buf_)) {
    ++line_;
    if (!buf_.empty() && buf_.back() == '\r') buf_.pop_back();
    std::size_t first = buf_.find_first_not_of(" \t");
    if (first == std::string::npos) continue;
    if (skip_comments && buf_[first] == '#') continue;
    fields_.clear();
    std::string_view s(buf_);
    if (sep_ == ' ') {
      std::size_t i = 0;
      while (i < s.size()) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
        if (i >= s.size()) break;
        std::size_t j = i;
        while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
        fields_.push_back(s.substr(i, j - i));
        i = j;
      }
    } else {
      std::size_t i = 0;
      while (true) {
        std::size_t j = s.find(sep_, i);
        std::string_view f = s.substr(i, j == std::string_view::npos ? std::string_view::npos : j - i);
        while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
        while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
        fields_.push_back(f);
        if (j == std::string_view::npos) break;
        i = j + 1;
      }
    }
    return true;
  }
  if (in_.bad()) throw InputError(name_, line_, "read error");
  return false;
}

void LineReader::fail(const std::string& problem) const { throw InputError(name_, line_, problem); }

void LineReader::expect_fields(std::size_t n) const {
  if (fields_.size() != n) {
    fail("expected " + std::to_string(n) + " columns, found " + std::to_string(fields_.size()));
  }
}

void LineReader::expect_header(const std::vector<std::string>& names) const {
  std::string want;
  for (std::size_t i = 0; i < names.size(); ++i) want += (i ? "," : "") + names[i];
  for (std::size_t i = 0; i < fields_.size(); ++i) {
    if (i >= names.size()) fail("unknown column '" + std::string(fields_[i]) + "' (expected header " + want + ")");
    if (fields_[i] != names[i]) {
      fail("column " + std::to_string(i + 1) + " is '" + std::string(fields_[i]) + "', expected '" +
           names[i] + "' (expected header " + want + ")");
    }
  }
  if (fields_.size() < names.size()) fail("missing column '" + names[fields_.size()] + "' (expected header " + want + ")");
}

namespace {
// The whole field as a number (from_chars; a leading '+' allowed); false when it is not one.
template <class T>
bool parse_number(std::string_view f, T& v) {
  const char* b = f.data();
  const char* e = f.data() + f.size();
  if (!f.empty() && *b == '+') ++b;
  const auto [p, ec] = std::from_chars(b, e, v);
  return !f.empty() && ec == std::errc() && p == e;
}
}  // namespace

double LineReader::get_double(std::size_t i, bool allow_nan) const {
  std::string_view f = fields_.at(i);
  double v = 0;
  if (!parse_number(f, v)) {
    fail("column " + std::to_string(i + 1) + ": '" + std::string(f) + "' is not a number");
  }
  if (std::isnan(v) && !allow_nan) fail("column " + std::to_string(i + 1) + " is NaN");
  if (std::isinf(v)) fail("column " + std::to_string(i + 1) + " is infinite");
  return v;
}

std::int64_t LineReader::get_int(std::size_t i) const {
  std::string_view f = fields_.at(i);
  std::int64_t v = 0;
  if (!parse_number(f, v)) {
    fail("column " + std::to_string(i + 1) + ": '" + std::string(f) + "' is not an integer");
  }
  return v;
}

AtomicWriter::AtomicWriter(fs::path file) : path_(std::move(file)) {
  tmp_ = path_;
  tmp_ += ".partial";
  if (path_.has_parent_path()) fs::create_directories(path_.parent_path());
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw InputError(path_.string(), "", "cannot open for writing");
}

AtomicWriter::~AtomicWriter() {
  if (!done_) {
    out_.close();
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void AtomicWriter::commit() {
  out_.flush();
  if (!out_) throw InputError(path_.string(), "", "write failed");
  out_.close();
  fs::rename(tmp_, path_);
  done_ = true;
}

void write_file_atomic(const fs::path& file, std::string_view bytes) {
  AtomicWriter w(file);
  w.out().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  w.commit();
}

void append_double(std::string& s, double v) {
  if (std::isnan(v)) {
    s += "nan";
    return;
  }
  s += std::isinf(v) ? (v > 0 ? "inf" : "-inf") : number_text(v);
}

void append_int(std::string& s, std::int64_t v) {
  char buf[24];
  auto [p, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  s.append(buf, p);
}

}  // namespace twist::io
