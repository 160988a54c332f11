// SplitMix64 (Steele, Lea and Flood, 2014): the project's one small portable generator, so that
// a seed gives the same samples everywhere (std:: distributions are implementation-defined).
#pragma once

#include <cstdint>

namespace twist {

constexpr std::uint64_t kSplitMix64Gamma = 0x9E3779B97F4A7C15ull;

// The output for state x (the state then advances by kSplitMix64Gamma); also a good 64-bit
// hash, for counter-based streams.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += kSplitMix64Gamma;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace twist
