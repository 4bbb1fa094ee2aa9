#include "omni/io/output_file.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "omni/core/testing.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// While it lives, every file this process writes is limited to `bytes` (RLIMIT_FSIZE): a write
// past it fails with EFBIG, as a full disk fails with ENOSPC. SIGXFSZ is ignored meanwhile.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit l = saved_;
    l.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &l);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = nullptr;
};

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(OutputFile, AtomicWriteReplacesTheFileAndLeavesNoTemporary) {
  const fs::path dir = testing::fresh_temp_dir("output_atomic");
  write_file_atomic(dir / "a.json", "first\n");
  write_file_atomic(dir / "a.json", "second\n");
  EXPECT_EQ(slurp(dir / "a.json"), "second\n");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"a.json"});
  // A folder in the way is an error naming it, and stays.
  fs::create_directories(dir / "d" / "x");
  EXPECT_THROW(write_file_atomic(dir / "d", "x"), WriteError);
  EXPECT_TRUE(fs::is_directory(dir / "d" / "x"));
  // A missing parent folder is an error naming the file.
  try {
    write_file_atomic(dir / "no" / "b.json", "x");
    FAIL() << "no error";
  } catch (const WriteError& e) {
    EXPECT_NE(std::string(e.what()).find("b.json"), std::string::npos) << e.what();
  }
}

TEST(OutputFile, FailedAtomicWriteKeepsThePreviousFile) {
  const fs::path dir = testing::fresh_temp_dir("output_atomic_fail");
  write_file_atomic(dir / "report.json", "{\"old\": 1}\n");
  {
    const FileSizeLimit limit(64);
    try {
      write_file_atomic(dir / "report.json", std::string(1000, 'x'));
      FAIL() << "no error";
    } catch (const WriteError& e) {
      EXPECT_NE(std::string(e.what()).find("report.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("unchanged"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(slurp(dir / "report.json"), "{\"old\": 1}\n");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"report.json"});  // no temporary left
}

TEST(OutputFile, NothingIsWrittenThroughASymlink) {
  const fs::path dir = testing::fresh_temp_dir("output_links");
  fs::create_directories(dir / "outside");
  fs::create_directories(dir / "out");
  std::ofstream(dir / "outside" / "precious.txt") << "keep";
  fs::create_symlink(dir / "outside" / "precious.txt", dir / "out" / "report.json");
  write_json_atomic(dir / "out" / "report.json", {{"a", 1}});
  EXPECT_EQ(slurp(dir / "outside" / "precious.txt"), "keep");
  EXPECT_FALSE(fs::is_symlink(dir / "out" / "report.json"));
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "out" / "report.json"))["a"], 1);

  // open_output_fd: replaces a link when truncating, refuses one when appending.
  fs::create_symlink(dir / "outside" / "precious.txt", dir / "out" / "a.jsonl");
  EXPECT_THROW(open_output_fd(dir / "out" / "a.jsonl", true), WriteError);
  const int fd = open_output_fd(dir / "out" / "a.jsonl", false);
  EXPECT_GE(fd, 0);
  ::close(fd);
  EXPECT_FALSE(fs::is_symlink(dir / "out" / "a.jsonl"));
  EXPECT_EQ(slurp(dir / "outside" / "precious.txt"), "keep");

  // A linked sub-folder is refused; a real one is created.
  fs::create_directory_symlink(dir / "outside", dir / "out" / "dem");
  EXPECT_THROW(make_output_subdir(dir / "out" / "dem"), WriteError);
  make_output_subdir(dir / "out" / "viz" / "top");
  EXPECT_TRUE(fs::is_directory(dir / "out" / "viz" / "top"));
  std::ofstream(dir / "out" / "file") << "x";
  EXPECT_THROW(make_output_subdir(dir / "out" / "file"), WriteError);

  remove_symlink(dir / "out" / "dem");
  EXPECT_FALSE(fs::exists(fs::symlink_status(dir / "out" / "dem")));
  EXPECT_TRUE(fs::is_directory(dir / "outside"));
}

TEST(OutputFile, ImagesAreWrittenAtomically) {
  const fs::path dir = testing::fresh_temp_dir("output_image");
  const cv::Mat img(4, 6, CV_8UC1, cv::Scalar(7));
  write_image_atomic(dir / "a.png", img);
  const cv::Mat back = cv::imread((dir / "a.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(back.at<std::uint8_t>(2, 3), 7);
  EXPECT_THROW(write_image_atomic(dir / "a.nosuchformat", img), WriteError);
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"a.png"});
}

TEST(OutputFile, DumpJsonReplacesInvalidUtf8) {
  const nlohmann::json j = {{"bad_lines", {std::string("line 3: got '\xff\xfe'")}}};
  EXPECT_THROW(j.dump(), nlohmann::json::type_error);
  const std::string s = dump_json(j, 2);
  EXPECT_NE(s.find("line 3: got '\xEF\xBF\xBD"), std::string::npos) << s;  // U+FFFD
  EXPECT_TRUE(nlohmann::json::accept(s));
}

TEST(OutputFile, CheckOutputFileRefusesAnExistingPathUnlessForce) {
  const fs::path dir = testing::fresh_temp_dir("output_check");
  EXPECT_NO_THROW(check_output_file(dir / "new.json", false, "--report"));
  std::ofstream(dir / "old.json") << "{}";
  try {
    check_output_file(dir / "old.json", false, "--report");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("old.json"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(check_output_file(dir / "old.json", true, "--report"));
  fs::create_symlink(dir / "nowhere", dir / "dangling.json");
  EXPECT_THROW(check_output_file(dir / "dangling.json", false, "--report"), Error);
  EXPECT_THROW(check_output_file(dir, true, "--report"), Error);  // a folder, even with --force
}

TEST(OutputFile, SameFileSeesLinksAndDotDot) {
  const fs::path dir = testing::fresh_temp_dir("output_same");
  std::ofstream(dir / "a.jsonl") << "{}\n";
  fs::create_directories(dir / "sub");
  fs::create_symlink(dir / "a.jsonl", dir / "link.jsonl");
  fs::create_hard_link(dir / "a.jsonl", dir / "hard.jsonl");
  EXPECT_TRUE(same_file(dir / "a.jsonl", dir / "sub" / ".." / "a.jsonl"));
  EXPECT_TRUE(same_file(dir / "a.jsonl", dir / "link.jsonl"));
  EXPECT_TRUE(same_file(dir / "a.jsonl", dir / "hard.jsonl"));
  EXPECT_FALSE(same_file(dir / "a.jsonl", dir / "b.jsonl"));
  EXPECT_TRUE(same_file(dir / "new.json", dir / "sub" / ".." / "new.json"));  // neither exists
}

TEST(OutputFile, OutputDirIsCheckedAndLockedForTheRun) {
  const fs::path dir = testing::fresh_temp_dir("output_dir");
  std::ofstream(dir / "file") << "x";
  try {
    OutputDir d(dir / "file", true);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("got a file"), std::string::npos) << e.what();
  }
  {
    const OutputDir held(dir / "out", false);
    EXPECT_TRUE(fs::is_directory(dir / "out"));
    try {
      OutputDir second(dir / "out", true);
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("another omnistereo run"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find((dir / "out").string()), std::string::npos) << e.what();
    }
  }
  // Released with the object; the lock file alone does not make the folder non-empty.
  EXPECT_NO_THROW(OutputDir(dir / "out", false));
  std::ofstream(dir / "out" / "obstacles.jsonl") << "{}\n";
  try {
    OutputDir d(dir / "out", false);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("non-empty folder"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(OutputDir(dir / "out", true));
}

}  // namespace
}  // namespace omni
