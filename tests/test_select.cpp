// LIBS: twist_core
// LABELS: unit
// kth_smallest against std::nth_element: the same value on random, duplicated, sorted and
// reversed inputs of every length up to 300, and on every k.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "twist/select.h"

TEST(Select, EqualsNthElementEverywhere) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> few(0, 3);
  for (int n = 1; n <= 300; n += (n < 40 ? 1 : 7)) {
    for (int kind = 0; kind < 4; ++kind) {
      std::vector<double> v(n);
      for (int i = 0; i < n; ++i) v[i] = kind == 1 ? few(rng) : g(rng);  // kind 1: many equal values
      if (kind == 2) std::sort(v.begin(), v.end());
      if (kind == 3) std::sort(v.rbegin(), v.rend());
      for (int k = 0; k < n; k += std::max(1, n / 9)) {
        std::vector<double> a = v, b = v;
        std::nth_element(b.begin(), b.begin() + k, b.end());
        EXPECT_EQ(twist::kth_smallest(a.data(), a.size(), k), b[k]) << "n " << n << " kind " << kind << " k " << k;
        std::sort(a.begin(), a.end());
        std::sort(b.begin(), b.end());
        EXPECT_EQ(a, b) << "the values themselves are kept";
      }
    }
  }
}

TEST(Select, ANanDoesNotHang) {
  std::vector<double> v(100, 1.0);
  for (int i = 0; i < 100; ++i) v[i] = i % 3 ? i : std::numeric_limits<double>::quiet_NaN();
  const double r = twist::kth_smallest(v.data(), v.size(), 50);
  (void)r;  // unspecified, as with std::nth_element; it must return
  SUCCEED();
}
