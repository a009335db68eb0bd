// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/hungarian.hpp"

#include "core/errors.hpp"

#include <cmath>
#include <limits>

namespace primrecon {

namespace {

// Minimum-cost assignment of every row of an n × m cost matrix (n <= m) to a distinct column,
// with row and column potentials u, v kept feasible (u[i] + v[j] <= cost[i][j]); 1-based
// internally, column 0 is the virtual start of each augmenting path.
std::vector<int> min_cost_rows(const std::vector<std::vector<double>>& cost, std::size_t n, std::size_t m) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0);
  std::vector<std::size_t> row_of(m + 1, 0), way(m + 1, 0);
  for (std::size_t i = 1; i <= n; ++i) {
    row_of[0] = i;
    std::size_t j0 = 0;
    std::vector<double> minv(m + 1, inf);
    std::vector<char> used(m + 1, 0);
    do {
      used[j0] = 1;
      const std::size_t i0 = row_of[j0];
      double delta = inf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (std::size_t j = 0; j <= m; ++j) {
        if (used[j]) {
          u[row_of[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (row_of[j0] != 0);
    do {  // flip the augmenting path
      const std::size_t j1 = way[j0];
      row_of[j0] = row_of[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> col_of_row(n, -1);
  for (std::size_t j = 1; j <= m; ++j)
    if (row_of[j] != 0) col_of_row[row_of[j] - 1] = int(j - 1);
  return col_of_row;
}

}  // namespace

std::vector<int> max_weight_assignment(const std::vector<std::vector<double>>& score) {
  const std::size_t rows = score.size();
  if (rows == 0) return {};
  const std::size_t cols = score[0].size();
  for (const auto& r : score) {
    if (r.size() != cols) throw UsageError("assignment: the score matrix rows differ in length");
    for (double x : r)
      if (!std::isfinite(x)) throw UsageError("assignment: the score matrix has a non-finite entry");
  }
  if (cols == 0) return std::vector<int>(rows, -1);
  if (rows <= cols) {
    std::vector<std::vector<double>> cost(rows, std::vector<double>(cols));
    for (std::size_t i = 0; i < rows; ++i)
      for (std::size_t j = 0; j < cols; ++j) cost[i][j] = -score[i][j];
    return min_cost_rows(cost, rows, cols);
  }
  // More rows than columns: assign the columns to rows instead.
  std::vector<std::vector<double>> cost(cols, std::vector<double>(rows));
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j) cost[j][i] = -score[i][j];
  const std::vector<int> row_of_col = min_cost_rows(cost, cols, rows);
  std::vector<int> out(rows, -1);
  for (std::size_t j = 0; j < cols; ++j) out[std::size_t(row_of_col[j])] = int(j);
  return out;
}

}  // namespace primrecon
