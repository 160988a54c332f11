// Line-oriented text files (CSV and whitespace-separated) with exact error positions.
// Every parse error names the file and the 1-based line, as an editor shows it.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "twist/error.h"
#include "twist/types.h"

namespace twist::io {

namespace fs = std::filesystem;

// Reads a file line by line and splits each line into fields.
// sep == ',' for CSV, sep == ' ' for whitespace-separated (runs of blanks or tabs).
class LineReader {
 public:
  LineReader(fs::path file, char sep);
  // Next non-empty line (comment lines starting with '#' are skipped when skip_comments);
  // false at the end of the file.
  bool next();
  long line() const { return line_; }
  const std::vector<std::string_view>& fields() const { return fields_; }
  const std::string& file() const { return name_; }

  // Requires exactly n fields on the current line.
  void expect_fields(std::size_t n) const;
  // Requires the current line to be exactly this header (names and order).
  void expect_header(const std::vector<std::string>& names) const;

  double get_double(std::size_t i, bool allow_nan = false) const;
  std::int64_t get_int(std::size_t i) const;
  [[noreturn]] void fail(const std::string& problem) const;

  bool skip_comments = true;

 private:
  fs::path path_;
  std::string name_;
  std::ifstream in_;
  std::string buf_;
  std::vector<std::string_view> fields_;
  char sep_;
  long line_ = 0;
};

// Writes to FILE.partial and renames to FILE on commit(): a reader never sees a half-written
// file as if it were whole. Destroyed without commit() the partial file is removed.
class AtomicWriter {
 public:
  explicit AtomicWriter(fs::path file);
  ~AtomicWriter();
  AtomicWriter(const AtomicWriter&) = delete;
  AtomicWriter& operator=(const AtomicWriter&) = delete;
  std::ofstream& out() { return out_; }
  void commit();
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  fs::path tmp_;
  std::ofstream out_;
  bool done_ = false;
};

// The whole of `bytes` as FILE, through an AtomicWriter (reports, plots, JSON).
void write_file_atomic(const fs::path& file, std::string_view bytes);

// Shortest text that reads back as the same double ("nan" for NaN).
void append_double(std::string& s, double v);
void append_int(std::string& s, std::int64_t v);

}  // namespace twist::io
