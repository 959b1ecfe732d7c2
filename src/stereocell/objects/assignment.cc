#include "stereocell/objects/assignment.h"

#include <algorithm>
#include <limits>

namespace stereocell::objects {

std::vector<int> SolveAssignment(const std::vector<std::vector<double>>& cost,
                                 double forbidden) {
  const int rows = static_cast<int>(cost.size());
  if (rows == 0) return {};
  const int cols = static_cast<int>(cost[0].size());
  std::vector<int> result(rows, -1);
  if (cols == 0) return result;
  // Square matrix of side n; padding and forbidden pairs cost `big`, so
  // any assignment of real pairs is preferred to them.
  const int n = std::max(rows, cols);
  const double big = forbidden * (n + 1);
  auto at = [&](int i, int j) {
    if (i >= rows || j >= cols) return big;
    return cost[i][j] >= forbidden ? big : cost[i][j];
  };
  // Potentials u, v; p[j] the row matched to column j (1-based, 0 = none).
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(n + 1, 0);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(n + 1, kInf);
    std::vector<char> used(n + 1, 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = kInf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = at(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= n; ++j) {
    const int i = p[j] - 1;
    if (i >= 0 && i < rows && j - 1 < cols && cost[i][j - 1] < forbidden) {
      result[i] = j - 1;
    }
  }
  return result;
}

}  // namespace stereocell::objects
