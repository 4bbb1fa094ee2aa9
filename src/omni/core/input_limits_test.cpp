#include "omni/core/input_limits.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>

#include "omni/core/error.hpp"
#include "omni/core/testing.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(InputLimits, ReadsARegularFile) {
  const fs::path dir = testing::fresh_temp_dir("limits_read");
  std::ofstream(dir / "a.txt") << "hello\n";
  EXPECT_EQ(read_text_file(dir / "a.txt", "a text file", 100), "hello\n");
}

// Issue 14: a FIFO blocked for ever, /dev/zero was read without limit, a folder was "no such
// file".
TEST(InputLimits, FifoDeviceAndFolderAreNamedNotRead) {
  const fs::path dir = testing::fresh_temp_dir("limits_kinds");
  ASSERT_EQ(mkfifo((dir / "fifo").c_str(), 0600), 0);
  EXPECT_NE(error_of([&] { read_text_file(dir / "fifo", "a text file", 100); }).find("a FIFO"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_text_file("/dev/zero", "a text file", 100); })
                .find("a character device"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_text_file(dir, "a text file", 100); }).find("a folder"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_text_file(dir / "none", "a text file", 100); })
                .find("no such file"),
            std::string::npos);
  fs::create_symlink(dir / "loop_a", dir / "loop_b");
  fs::create_symlink(dir / "loop_b", dir / "loop_a");
  EXPECT_NE(error_of([&] { read_text_file(dir / "loop_a", "a text file", 100); })
                .find("a symlink loop"),
            std::string::npos);
}

TEST(InputLimits, FileOverTheLimitIsAnError) {
  const fs::path dir = testing::fresh_temp_dir("limits_size");
  std::ofstream(dir / "big.txt") << std::string(101, 'x');
  const std::string e = error_of([&] { read_text_file(dir / "big.txt", "a text file", 100); });
  EXPECT_NE(e.find("at most 100 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("got 101 bytes"), std::string::npos) << e;
}

TEST(InputLimits, LineReaderBoundsTheLineAndStripsCr) {
  const fs::path dir = testing::fresh_temp_dir("limits_lines");
  std::ofstream(dir / "a.csv") << "one\r\ntwo\n" << std::string(50, 'x') << "\nlast";
  LineReader r(dir / "a.csv", "a table", 1000, 20);
  std::string line;
  ASSERT_TRUE(r.next(line));
  EXPECT_EQ(line, "one");
  ASSERT_TRUE(r.next(line));
  EXPECT_EQ(line, "two");
  const std::string e = error_of([&] { r.next(line); });
  EXPECT_NE(e.find("a.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("at most 20 bytes"), std::string::npos) << e;
  EXPECT_THROW(LineReader("/dev/zero", "a table"), Error);
}

TEST(InputLimits, MessagesTruncateHugeValues) {
  EXPECT_EQ(truncate_for_message("short"), "short");
  const std::string cut = truncate_for_message(std::string(50'000'000, 'v'));
  EXPECT_LT(cut.size(), 120u);
  EXPECT_NE(cut.find("50000000 characters"), std::string::npos);
  // Errors cut what they got from outside as well.
  EXPECT_LT(std::string(Error("f", "k", "x", std::string(1'000'000, 'g')).what()).size(), 300u);
}

// Issue 14: a JSON line nested ~52,000 levels overflowed the stack while printing the error.
TEST(InputLimits, JsonNestingDepthIgnoresStrings) {
  EXPECT_EQ(json_nesting_depth(R"({"a": [1, {"b": "[[[[\"{{"}]})"), 3);
  const std::string deep = std::string(52'000, '[') + std::string(52'000, ']');
  EXPECT_GT(json_nesting_depth(deep), limits::kMaxNestingDepth);
}

// Issue 14: rig.yaml / corner files nested 50,000 levels overflowed OpenCV FileStorage.
TEST(InputLimits, StorageNestingPrescan) {
  EXPECT_NO_THROW(check_storage_nesting(
      "%YAML:1.0\n---\nformat_version: 1\ncameras:\n  - { name: left, image_size: [ 1, 2 ] }\n"
      "name: 'a [[[[ in quotes'\n# [[[[[ a comment\n",
      "rig.yaml"));
  const std::string e = error_of([] {
    check_storage_nesting("format_version: " + std::string(50'000, '[') + "1", "rig.yaml");
  });
  EXPECT_NE(e.find("rig.yaml:1"), std::string::npos) << e;
  EXPECT_NE(e.find("nesting of at most"), std::string::npos) << e;
  EXPECT_THROW(check_storage_nesting("a:\n" + std::string(300, ' ') + "b: 1\n", "x.yaml"), Error);
  EXPECT_THROW(check_storage_nesting("<?xml version=\"1.0\"?>\n<opencv_storage>" +
                                         std::string(100 * 3, 'x').replace(0, 0, [] {
                                           std::string s;
                                           for (int i = 0; i < 100; ++i) s += "<a>";
                                           return s;
                                         }()),
                                     "c.xml"),
               Error);
  // Found by fuzz_corner_file: OpenCV's XML parser crashed on an '=' at the end of the text.
  EXPECT_THROW(check_storage_nesting("<?xml n=", "c.xml"), Error);
  EXPECT_THROW(check_storage_nesting("<?xml version=\"1.0\"?>\n<a b= \n\n", "c.xml"), Error);
  EXPECT_NO_THROW(check_storage_nesting("a: x=\n", "c.yaml"));
  EXPECT_NO_THROW(check_storage_nesting(
      "<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_0 type_id=\"opencv-matrix\"/>\n"
      "<a><b>1 2</b></a><a><b>1 2</b></a><a><b>1 2</b></a></opencv_storage>\n",
      "c.xml"));
}

}  // namespace
}  // namespace omni
