// Optimal assignment (Hungarian method with potentials, O(n² m)) on a rectangular matrix.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

namespace primrecon {

// Row-major rows × cols matrix of scores. Returns, per row, the column assigned to it (-1 when
// rows > cols leaves it out) so that each column is used at most once and the sum of the
// assigned scores is maximal. Throws UsageError for a ragged or non-finite matrix.
std::vector<int> max_weight_assignment(const std::vector<std::vector<double>>& score);

}  // namespace primrecon
