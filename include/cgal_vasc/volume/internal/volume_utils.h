/// \file volume_utils.h
/// \brief Small helpers of the volume stage: compensated sums, sorted face keys, union-find.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace cgal_vasc::volume::internal {

/// \brief Neumaier (improved Kahan) summation in long double.
struct Neumaier_sum {
  long double sum = 0.0L, compensation = 0.0L;
  void add(long double x) {
    const long double t = sum + x;
    if (std::fabs(sum) >= std::fabs(x))
      compensation += (sum - t) + x;
    else
      compensation += (x - t) + sum;
    sum = t;
  }
  long double value() const { return sum + compensation; }
};

/// \brief Sorts a vertex triple ascending; returns the parity of the permutation (0 even, 1 odd).
inline int sort3(std::array<std::uint32_t, 3>& f) {
  int parity = 0;
  if (f[0] > f[1]) { std::swap(f[0], f[1]); parity ^= 1; }
  if (f[1] > f[2]) { std::swap(f[1], f[2]); parity ^= 1; }
  if (f[0] > f[1]) { std::swap(f[0], f[1]); parity ^= 1; }
  return parity;
}

/// \brief det(b - a, c - a, d - a) / 6 in long double (positive for a positively oriented tet).
inline long double signed_volume(const std::array<double, 3>& a, const std::array<double, 3>& b,
                                 const std::array<double, 3>& c, const std::array<double, 3>& d) {
  const long double ux = (long double)b[0] - a[0], uy = (long double)b[1] - a[1], uz = (long double)b[2] - a[2];
  const long double vx = (long double)c[0] - a[0], vy = (long double)c[1] - a[1], vz = (long double)c[2] - a[2];
  const long double wx = (long double)d[0] - a[0], wy = (long double)d[1] - a[1], wz = (long double)d[2] - a[2];
  return (ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx)) / 6.0L;
}

/// \brief Union-find with path halving and union by size.
class Union_find {
public:
  explicit Union_find(std::size_t n) : m_parent(n), m_size(n, 1) { std::iota(m_parent.begin(), m_parent.end(), std::size_t(0)); }
  std::size_t find(std::size_t x) {
    while (m_parent[x] != x) {
      m_parent[x] = m_parent[m_parent[x]];
      x = m_parent[x];
    }
    return x;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a == b)
      return;
    if (m_size[a] < m_size[b])
      std::swap(a, b);
    m_parent[b] = a;
    m_size[a] += m_size[b];
  }

private:
  std::vector<std::size_t> m_parent;
  std::vector<std::size_t> m_size;
};

} // namespace cgal_vasc::volume::internal
