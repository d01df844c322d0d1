// SPDX-License-Identifier: Apache-2.0
// Goal search, travel order: the goals in the order the robot visits them from its start, the
// shortest open path: exact over all orders up to 8 goals, nearest-neighbour beyond.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace bimproj::planning {

/// A permutation of the indices of `at` (xy [m], at least one). Of equally long orders the
/// first in lexicographic order wins; nearest-neighbour ties take the lower index.
std::vector<size_t> travel_order(const std::vector<Eigen::Vector2d>& at, const Eigen::Vector2d& start);

}  // namespace bimproj::planning
