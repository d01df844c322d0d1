// SPDX-License-Identifier: Apache-2.0
#include "planning/travel.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

namespace bimproj::planning {

std::vector<size_t> travel_order(const std::vector<Eigen::Vector2d>& at, const Eigen::Vector2d& start) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const size_t m = at.size();
  if (m == 0) return {};
  std::vector<size_t> order(m), best_order;
  std::iota(order.begin(), order.end(), 0);
  if (m <= 8) {
    double best_len = kInf;
    do {
      double len = (at[order[0]] - start).norm();
      for (size_t i = 1; i < m; ++i) len += (at[order[i]] - at[order[i - 1]]).norm();
      if (len < best_len - 1e-12) {
        best_len = len;
        best_order = order;
      }
    } while (std::next_permutation(order.begin(), order.end()));
  } else {
    std::vector<char> used(m, 0);
    Eigen::Vector2d cur = start;
    for (size_t k = 0; k < m; ++k) {
      size_t bi = 0;
      double bd = kInf;
      for (size_t i = 0; i < m; ++i)
        if (!used[i] && (at[i] - cur).norm() < bd) {
          bd = (at[i] - cur).norm();
          bi = i;
        }
      used[bi] = 1;
      best_order.push_back(bi);
      cur = at[bi];
    }
  }
  return best_order;
}

}  // namespace bimproj::planning
