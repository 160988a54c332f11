// The k-th smallest of n values, as std::nth_element finds it, with branch-free partitions.
//
// The robust solvers take medians of residuals every iteration (MAD scales, LMedS scores,
// per-patch depths). std::nth_element's partition branches on each comparison, and on random
// residuals half of those branches are mispredicted: it was a fifth of the event front-end's
// wall time while being 3% of its instructions. Here each partition step is a swap and an
// add of the comparison (Lomuto, branch-free); when the pivot is the least value the values
// equal to it are gathered (so that duplicates make progress); short ranges finish by
// insertion sort.
// The value returned is the exact k-th smallest: the same as nth_element's, bit for bit.
#pragma once

#include <algorithm>
#include <cstddef>

namespace twist {

// Reorders v[0, n) and returns the k-th smallest (k < n). A NaN leaves the order to
// std::nth_element (unspecified, as it is there).
inline double kth_smallest(double* v, std::size_t n, std::size_t k) {
  std::size_t lo = 0, hi = n;
  while (hi - lo > 16) {
    const double a = v[lo], b = v[lo + (hi - lo) / 2], c = v[hi - 1];
    const double p = std::max(std::min(a, b), std::min(std::max(a, b), c));  // median of 3
    // [lo, i): < p, [i, hi): >= p.
    std::size_t i = lo;
    for (std::size_t j = lo; j < hi; ++j) {
      const double x = v[j];
      v[j] = v[i];
      v[i] = x;
      i += x < p;
    }
    if (k < i) {
      hi = i;
      continue;
    }
    if (i > lo) {
      lo = i;
      continue;
    }
    // p is the least value: [lo, m) == p, [m, hi) > p (rare with continuous values).
    std::size_t m = lo;
    for (std::size_t j = lo; j < hi; ++j) {
      const double x = v[j];
      v[j] = v[m];
      v[m] = x;
      m += x == p;
    }
    if (m == lo) {  // no value at the pivot either: a NaN among them; the standard way
      std::nth_element(v + lo, v + k, v + hi);
      return v[k];
    }
    if (k < m) return p;
    lo = m;
  }
  for (std::size_t j = lo + 1; j < hi; ++j) {
    const double x = v[j];
    std::size_t i = j;
    for (; i > lo && v[i - 1] > x; --i) v[i] = v[i - 1];
    v[i] = x;
  }
  return v[k];
}

}  // namespace twist
