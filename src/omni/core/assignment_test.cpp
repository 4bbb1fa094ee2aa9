#include "omni/core/assignment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

namespace omni {
namespace {

double total(const Eigen::MatrixXd& c, const std::vector<int>& a) {
  double t = 0;
  for (int r = 0; r < int(a.size()); ++r)
    if (a[r] >= 0) t += c(r, a[r]);
  return t;
}

TEST(Assignment, FindsTheOptimumWhereGreedyFails) {
  // Greedy takes (0,0)=1 first and must then pay (1,1)=10: 11. The optimum is 2 + 3 = 5.
  Eigen::MatrixXd c(2, 2);
  c << 1, 2, 3, 10;
  const std::vector<int> a = hungarian_assign(c);
  EXPECT_EQ(a, (std::vector<int>{1, 0}));
}

TEST(Assignment, MatchesBruteForceOnRandomSquareMatrices) {
  std::srand(3);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd c = Eigen::MatrixXd::Random(5, 5).array().abs();
    std::vector<int> perm(5);
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e9;
    do best = std::min(best, total(c, perm));
    while (std::next_permutation(perm.begin(), perm.end()));
    EXPECT_NEAR(total(c, hungarian_assign(c)), best, 1e-9);
  }
}

TEST(Assignment, RectangularBothWays) {
  Eigen::MatrixXd c(2, 3);
  c << 5, 1, 9, 4, 2, 3;
  EXPECT_EQ(hungarian_assign(c), (std::vector<int>{1, 2}));
  const Eigen::MatrixXd t = c.transpose();
  EXPECT_EQ(hungarian_assign(t), (std::vector<int>{-1, 0, 1}));
}

TEST(Assignment, ForbiddenPairsAreNeverTakenAndMorePairsWin) {
  Eigen::MatrixXd c(2, 2);
  // Row 0 could take col 0 (cost 0) but then row 1 (allowed only on col 0) would go without:
  // two allowed pairs beat one cheap pair.
  c << 0, 100, 1, kForbiddenCost;
  EXPECT_EQ(hungarian_assign(c), (std::vector<int>{1, 0}));
  c << kForbiddenCost, kForbiddenCost, 1, kForbiddenCost;
  EXPECT_EQ(hungarian_assign(c), (std::vector<int>{-1, 0}));
  EXPECT_TRUE(hungarian_assign(Eigen::MatrixXd(0, 3)).empty());
  EXPECT_EQ(hungarian_assign(Eigen::MatrixXd(2, 0)), (std::vector<int>{-1, -1}));
}

}  // namespace
}  // namespace omni
