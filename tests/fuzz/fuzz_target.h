// What every fuzz target shares: the input bytes as a file (the readers take paths), and the one
// rule of a reader: bad bytes give twist::InputError; anything else (another exception, a
// crash, a sanitizer report, a hang) is a bug that libFuzzer reports.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "twist/error.h"

namespace twist::fuzz {

// A folder of this process (libFuzzer's -jobs runs several processes side by side).
inline std::filesystem::path scratch() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("twist_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes the input to scratch()/name and runs read(path); InputError is the expected refusal.
template <class Read>
int on_file(const std::uint8_t* data, std::size_t size, const std::string& name, Read read) {
  const std::filesystem::path file = scratch() / name;
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    read(file);
  } catch (const twist::InputError&) {
  } catch (const std::exception& e) {
    std::cerr << "fuzz: not an InputError: " << e.what() << "\n";
    std::abort();
  }
  return 0;
}

// A reader's output broke its own contract (a round trip differed, a value it promises to check).
[[noreturn]] inline void contract(const char* what) {
  std::cerr << "fuzz: contract broken: " << what << "\n";
  std::abort();
}

}  // namespace twist::fuzz
