// The corner-file readers of calibration.hpp on hostile files (issue 14).
#include <gtest/gtest.h>

#include <fstream>

#include "omni/camera/calibration.hpp"
#include "omni/core/error.hpp"
#include "omni/core/testing.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

std::string read_error(const fs::path& left, const fs::path& right, const fs::path& object) {
  try {
    read_corner_files(left.string(), right.string(), object.string(), {640, 480});
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A corner file nested 50,000 levels deep overflowed OpenCV FileStorage's recursive parser.
TEST(CornerFileInput, DeeplyNestedFileIsAnError) {
  const fs::path dir = testing::fresh_temp_dir("corner_files_deep");
  std::ofstream(dir / "left.yaml") << "%YAML:1.0\n---\nimage_0: " << std::string(50'000, '[')
                                   << "1" << std::string(50'000, ']') << "\n";
  const std::string e = read_error(dir / "left.yaml", dir / "left.yaml", dir / "left.yaml");
  EXPECT_NE(e.find("left.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("nesting of at most"), std::string::npos) << e;
}

TEST(CornerFileInput, ReadsValidFilesAndRefusesOddMatricesAndDevices) {
  const fs::path dir = testing::fresh_temp_dir("corner_files_ok");
  std::ofstream(dir / "l.yaml") << "%YAML:1.0\n---\nimage_0: [ 10, 20, 30, 40, 50, 60, 70, 80 ]\n";
  std::ofstream(dir / "o.yaml") << "%YAML:1.0\n---\nimage_0: !!opencv-matrix\n  rows: 4\n  cols: 1\n"
                                   "  dt: \"3d\"\n  data: [ 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0 ]\n";
  EXPECT_EQ(read_error(dir / "l.yaml", dir / "l.yaml", dir / "o.yaml"), "");
  std::ofstream(dir / "big.yaml") << "%YAML:1.0\n---\nimage_0: !!opencv-matrix\n  rows: 100000\n"
                                     "  cols: 100000\n  dt: d\n  data: [ 1, 2 ]\n";
  EXPECT_NE(read_error(dir / "big.yaml", dir / "l.yaml", dir / "o.yaml").find("rows x cols"),
            std::string::npos);
  EXPECT_NE(read_error("/dev/zero", dir / "l.yaml", dir / "o.yaml").find("a character device"),
            std::string::npos);
  EXPECT_NE(read_error(dir, dir / "l.yaml", dir / "o.yaml").find("a folder"), std::string::npos);
}

// Found by fuzzing the rig reader (the same OpenCV parser): std::length_error from OpenCV, and a
// root that is a list.
TEST(CornerFileInput, OpenCvParserFailuresAreErrors) {
  const fs::path dir = testing::fresh_temp_dir("corner_files_fuzz");
  // "<?xml n=": OpenCV's XML parser dereferenced a null pointer (SIGSEGV), found by
  // fuzz_corner_file; it is refused before OpenCV sees it.
  for (const std::string& text :
       {std::string("%YAML:1.\n{6:5, :"), std::string("%YAML:1.\n- 1\n"), std::string("<?xml n="),
        std::string("<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_0 n=\n\n"),
        // The same crash behind NUL bytes (fuzz_corner_file, 600 s run), and the YAML hang.
        std::string("<?xml version=\0\0\"?>\n<opencv_storage>\n", 37),
        std::string("%YAML:1.\n---!: []}\n-")}) {
    std::ofstream(dir / "c.yaml") << text;
    const std::string e = read_error(dir / "c.yaml", dir / "c.yaml", dir / "c.yaml");
    EXPECT_NE(e.find("c.yaml"), std::string::npos) << text << ": " << e;
  }
}

}  // namespace
}  // namespace omni
