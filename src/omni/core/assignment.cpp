#include "omni/core/assignment.hpp"

#include <algorithm>
#include <cmath>

namespace omni {

namespace {

// The e-maxx formulation for n <= m (1-based, column 0 is the virtual start): a[i][j] for
// i in [1, n], j in [1, m]; p[j] = the row assigned to column j.
template <class Cost>
void solve(int n, int m, const Cost& a, AssignmentScratch& s) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  s.u.assign(n + 1, 0.0);
  s.v.assign(m + 1, 0.0);
  s.p.assign(m + 1, 0);
  s.way.assign(m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    s.p[0] = i;
    int j0 = 0;
    s.minv.assign(m + 1, kInf);
    s.used.assign(m + 1, 0);
    do {
      s.used[j0] = 1;
      const int i0 = s.p[j0];
      double delta = kInf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (s.used[j]) continue;
        const double cur = a(i0, j) - s.u[i0] - s.v[j];
        if (cur < s.minv[j]) {
          s.minv[j] = cur;
          s.way[j] = j0;
        }
        if (s.minv[j] < delta) {
          delta = s.minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (s.used[j]) {
          s.u[s.p[j]] += delta;
          s.v[j] -= delta;
        } else {
          s.minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (s.p[j0] != 0);
    do {
      const int j1 = s.way[j0];
      s.p[j0] = s.p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
}

}  // namespace

void hungarian_assign(const Eigen::Ref<const Eigen::MatrixXd>& cost, std::vector<int>& row_to_col,
                      AssignmentScratch& scratch) {
  const int rows = int(cost.rows()), cols = int(cost.cols());
  row_to_col.assign(rows, -1);
  if (rows == 0 || cols == 0) return;
  // Forbidden pairs get a cost larger than any assignment of allowed pairs can reach, so that one
  // more allowed pair always beats any saving in cost; they are dropped afterwards.
  double lo = 0, hi = 0;
  bool any = false;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double x = cost(r, c);
      if (!std::isfinite(x)) continue;
      lo = any ? std::min(lo, x) : x;
      hi = any ? std::max(hi, x) : x;
      any = true;
    }
  if (!any) return;
  const double span = hi - lo;
  const double big = (span + 1.0) * double(std::min(rows, cols) + 1);
  const auto at = [&](int r, int c) {
    const double x = cost(r, c);
    return std::isfinite(x) ? x - lo : big;
  };
  if (rows <= cols) {
    solve(rows, cols, [&](int i, int j) { return at(i - 1, j - 1); }, scratch);
    for (int j = 1; j <= cols; ++j)
      if (scratch.p[j] > 0) row_to_col[scratch.p[j] - 1] = j - 1;
  } else {
    solve(cols, rows, [&](int i, int j) { return at(j - 1, i - 1); }, scratch);
    for (int j = 1; j <= rows; ++j)
      if (scratch.p[j] > 0) row_to_col[j - 1] = scratch.p[j] - 1;
  }
  for (int r = 0; r < rows; ++r)
    if (row_to_col[r] >= 0 && !std::isfinite(cost(r, row_to_col[r]))) row_to_col[r] = -1;
}

std::vector<int> hungarian_assign(const Eigen::Ref<const Eigen::MatrixXd>& cost) {
  AssignmentScratch scratch;
  std::vector<int> out;
  hungarian_assign(cost, out, scratch);
  return out;
}

}  // namespace omni
