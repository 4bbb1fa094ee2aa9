// The io readers on hostile input (issue 14, section 4): each test is built from the input that
// crashed, hung or was accepted wrongly before.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/testing.hpp"
#include "omni/io/dem_file.hpp"
#include "omni/io/ground_truth.hpp"
#include "omni/io/results.hpp"
#include "omni/io/sequence.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kHeader = "index,timestamp_ns,x,y,z,qw,qx,qy,qz\n";

// A 32x32 sequence folder with the given frames.csv (two frames' images when images is set).
fs::path make_sequence(const std::string& name, const std::string& csv, bool images = false) {
  const fs::path dir = testing::fresh_temp_dir("io_hostile_" + name);
  DefaultRigOptions o;
  o.image_size = 32;
  write_rig(default_forklift_rig(o), (dir / "rig.yaml").string());
  std::ofstream(dir / "frames.csv") << csv;
  if (images) {
    fs::create_directories(dir / "left");
    fs::create_directories(dir / "right");
    for (const char* n : {"000000.png", "000001.png"})
      for (const char* side : {"left", "right"})
        cv::imwrite((dir / side / n).string(), cv::Mat(32, 32, CV_8U, cv::Scalar(9)));
  }
  return dir;
}

TEST(HostileInput, DuplicateFrameIndexIsAnErrorNamingBothLines) {
  const fs::path dir = make_sequence(
      "dup", std::string(kHeader) + "0,0,0,0,0,1,0,0,0\n1,10,0,0,0,1,0,0,0\n0,20,0,0,0,1,0,0,0\n");
  const std::string e = error_of([&] { SequenceReader r(dir); });
  EXPECT_NE(e.find("frames.csv:4"), std::string::npos) << e;
  EXPECT_NE(e.find("first on line 2"), std::string::npos) << e;
}

TEST(HostileInput, DecreasingTimestampIsAnError) {
  const fs::path dir =
      make_sequence("time", std::string(kHeader) + "0,100,0,0,0,1,0,0,0\n1,50,0,0,0,1,0,0,0\n");
  const std::string e = error_of([&] { SequenceReader r(dir); });
  EXPECT_NE(e.find("frames.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("timestamp_ns"), std::string::npos) << e;
}

// An empty frames.csv gave "'--frames': expected a range".
TEST(HostileInput, EmptyFramesCsvIsAnErrorNamingTheFile) {
  for (const std::string& csv : {std::string(), std::string(kHeader)}) {
    const fs::path dir = make_sequence("empty", csv);
    const std::string e = error_of([&] { SequenceReader r(dir); });
    EXPECT_NE(e.find("frames.csv: expected at least one frame line"), std::string::npos) << e;
  }
}

// frames.csv as a FIFO blocked for ever; /dev/zero was read without limit.
TEST(HostileInput, FramesCsvThatIsNotARegularFileIsNamed) {
  const fs::path dir = make_sequence("fifo", "");
  fs::remove(dir / "frames.csv");
  ASSERT_EQ(mkfifo((dir / "frames.csv").c_str(), 0600), 0);
  EXPECT_NE(error_of([&] { SequenceReader r(dir); }).find("a FIFO"), std::string::npos);
  fs::remove(dir / "frames.csv");
  fs::create_symlink("/dev/zero", dir / "frames.csv");
  EXPECT_NE(error_of([&] { SequenceReader r(dir); }).find("a character device"), std::string::npos);
}

TEST(HostileInput, FrameCsvLinesAreBounded) {
  const fs::path dir = make_sequence("longline", std::string(kHeader) + std::string(10'000, '1'));
  EXPECT_NE(error_of([&] { SequenceReader r(dir); }).find("a line of at most 4096 bytes"),
            std::string::npos);
}

// A PNG header claiming 100000x100000 stopped the whole run (30000x30000 was decoded, 1 GB,
// before the size check): the header is checked first, the frame is refused by name.
TEST(HostileInput, HugePngHeaderIsRefusedBeforeDecoding) {
  const fs::path dir =
      make_sequence("png", std::string(kHeader) + "0,0,0,0,0,1,0,0,0\n1,1,0,0,0,1,0,0,0\n", true);
  const unsigned char header[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13,
                                  'I',  'H', 'D', 'R', 0, 0x01, 0x86, 0xa0, 0, 0x01, 0x86, 0xa0,
                                  8,    0,   0,   0,   0, 0, 0, 0};
  std::ofstream(dir / "left" / "000000.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(header), sizeof header);
  const SequenceReader r(dir);
  const std::string e = error_of([&] { r.load(0); });
  EXPECT_NE(e.find("left/000000.png"), std::string::npos) << e;
  EXPECT_NE(e.find("100000x100000"), std::string::npos) << e;
  EXPECT_NO_THROW(r.load(1));  // the next frame is still read
  // A folder or FIFO in place of an image is named as such, not "no such file".
  fs::remove(dir / "left" / "000001.png");
  fs::create_directories(dir / "left" / "000001.png");
  EXPECT_NE(error_of([&] { r.load(1); }).find("a folder"), std::string::npos);
  fs::remove(dir / "right" / "000001.png");
  fs::remove(dir / "left" / "000001.png");
  ASSERT_EQ(mkfifo((dir / "left" / "000001.png").c_str(), 0600), 0);
  EXPECT_NE(error_of([&] { r.load(1); }).find("a FIFO"), std::string::npos);
}

std::string nested(int levels) {
  return std::string(std::size_t(levels), '[') + std::string(std::size_t(levels), ']');
}

// A line nested ~52,000 levels overflowed the stack while the error message was formatted.
TEST(HostileInput, DeeplyNestedJsonLinesAreErrors) {
  const fs::path dir = testing::fresh_temp_dir("io_hostile_json");
  std::ofstream(dir / "obstacles.jsonl")
      << R"({"frame":0,"timestamp_ns":0,"obstacles":[]})" << "\n"
      << R"({"frame":1,"timestamp_ns":0,"obstacles":)" << nested(52'000) << "}\n";
  const std::string e = error_of([&] { read_obstacles((dir / "obstacles.jsonl").string()); });
  EXPECT_NE(e.find("obstacles.jsonl:2"), std::string::npos) << e;
  EXPECT_NE(e.find("nested at most 64"), std::string::npos) << e;
  std::vector<std::string> bad;
  EXPECT_EQ(read_obstacles((dir / "obstacles.jsonl").string(), &bad).size(), 1u);
  EXPECT_EQ(bad.size(), 1u);

  std::ofstream(dir / "objects.jsonl")
      << R"({"frame":0,"timestamp_ns":0,"objects":[{"id":1,"class":"pedestrian","cuboid":{"center":)"
      << nested(52'000) << R"(,"size":[1,1,1],"yaw":0}}]})" << "\n";
  EXPECT_NE(error_of([&] { read_gt_objects((dir / "objects.jsonl").string()); })
                .find("nested at most 64"),
            std::string::npos);

  fs::create_directories(dir / "dem");
  std::ofstream(dir / "dem" / "grid.json") << R"({"x_min":)" << nested(52'000) << "}";
  EXPECT_NE(error_of([&] { read_dem_grid(dir / "dem"); }).find("nested at most 64"),
            std::string::npos);
}

// Values echoed in messages are cut short: a huge list is described by its size.
TEST(HostileInput, HugeValuesAreNotEchoedInFull) {
  std::string line = R"({"frame":0,"timestamp_ns":0,"obstacles":[)";
  for (int i = 0; i < 100'000; ++i) line += "1,";
  line += "1],\"hypotheses\":7}";
  const fs::path dir = testing::fresh_temp_dir("io_hostile_echo");
  std::ofstream(dir / "obstacles.jsonl") << line << "\n";
  const std::string e = error_of([&] { read_obstacles((dir / "obstacles.jsonl").string()); });
  EXPECT_LT(e.size(), 400u) << e.substr(0, 400);
}

// /dev/zero as --pred or --gt was read without limit and evaluate then exited 0.
TEST(HostileInput, DevicesAndFoldersAsResultFilesAreNamed) {
  EXPECT_NE(error_of([] { read_obstacles("/dev/zero"); }).find("a character device"),
            std::string::npos);
  EXPECT_NE(error_of([] { read_gt_objects("/dev/zero"); }).find("a character device"),
            std::string::npos);
  const fs::path dir = testing::fresh_temp_dir("io_hostile_dir");
  EXPECT_NE(error_of([&] { read_scan(dir.string()); }).find("a folder"), std::string::npos);
  EXPECT_NE(error_of([&] { read_timing((dir / "none.json").string()); }).find("no such file"),
            std::string::npos);
}

TEST(HostileInput, DemGridSizeIsBounded) {
  EXPECT_NE(error_of([] {
              parse_dem_grid(R"({"x_min":0,"y_min":0,"cell_m":0.1,"cols":1000000,"rows":1})",
                             "grid.json");
            }).find("16384"),
            std::string::npos);
  EXPECT_NO_THROW(
      parse_dem_grid(R"({"x_min":0,"y_min":0,"cell_m":0.1,"cols":100,"rows":100})", "grid.json"));
}

}  // namespace
}  // namespace omni
