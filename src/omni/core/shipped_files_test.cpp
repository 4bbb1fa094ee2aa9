#include "omni/core/shipped_files.hpp"

#include <gtest/gtest.h>

namespace omni {
namespace {

namespace fs = std::filesystem;

// The test binary lies in the build tree (build/bin), so the source tree is its first root.
TEST(ShippedFiles, FindsTheSourceTreesModelsFromTheBuildTree) {
  const fs::path p = find_shipped("models/pedestrian-acf.json");
  ASSERT_FALSE(p.empty());
  EXPECT_TRUE(fs::equivalent(p, fs::path(OMNI_SOURCE_DIR) / "models" / "pedestrian-acf.json"));
}

TEST(ShippedFiles, FindsFolders) {
  const fs::path p = find_shipped("scenarios");
  ASSERT_FALSE(p.empty());
  EXPECT_TRUE(fs::is_regular_file(p / "warehouse-basic.yaml"));
}

TEST(ShippedFiles, MissingFileIsEmpty) {
  EXPECT_TRUE(find_shipped("models/no-such-model.json").empty());
}

TEST(ShippedFiles, RootsExistAndAreDistinct) {
  const std::vector<fs::path> roots = shipped_roots();
  ASSERT_FALSE(roots.empty());
  for (std::size_t i = 0; i < roots.size(); ++i) {
    EXPECT_TRUE(fs::is_directory(roots[i])) << roots[i];
    for (std::size_t j = 0; j < i; ++j) EXPECT_FALSE(fs::equivalent(roots[i], roots[j]));
  }
}

}  // namespace
}  // namespace omni
