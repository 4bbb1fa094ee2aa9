// What the command line does with hostile input (issue 14): clear errors with exit 1, or a frame
// skipped by name while the others are processed.
#include <gtest/gtest.h>

#include <fstream>

#include "cli_support.hpp"

namespace omni::test {
namespace {

namespace fs = std::filesystem;

// A 3-frame warehouse-basic clip at 128 px (simulated once).
const fs::path& small_sequence() {
  static const fs::path seq = [] {
    const fs::path dir = fresh_dir("hostile_seq");
    std::ofstream(dir / "s.yaml") << "name: tiny\nframe_rate_hz: 10\nduration_s: 0.3\n"
                                     "floor: {size: [20, 20]}\nrig: {image_size: 128}\n"
                                     "pedestrians:\n  - {waypoints: [[2, 1]]}\n";
    const CommandResult r = omnistereo("--quiet simulate --scenario " + (dir / "s.yaml").string() +
                                       " --out " + (dir / "seq").string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return dir / "seq";
  }();
  return seq;
}

// `--frames 0:99999999999999999999` gave a bare stoll error.
TEST(HostileInputCli, FrameRangeOverflowNamesTheFlag) {
  const fs::path out = fresh_dir("hostile_frames") / "out";
  const CommandResult r = omnistereo("run --input " + small_sequence().string() + " --out " +
                                     out.string() + " --frames 0:99999999999999999999");
  EXPECT_EQ(r.exit_code, 2) << r.output;  // a malformed flag value is bad usage
  EXPECT_NE(r.output.find("'--frames'"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("stoll"), std::string::npos) << r.output;
}

// A PNG header claiming 100000x100000 stopped the whole run and the later frames were lost.
TEST(HostileInputCli, HugePngHeaderSkipsThatFrameOnly) {
  const fs::path dir = fresh_dir("hostile_png");
  const fs::path seq = dir / "seq";
  fs::copy(small_sequence(), seq, fs::copy_options::recursive);
  const unsigned char header[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13,
                                  'I',  'H', 'D', 'R', 0, 0x01, 0x86, 0xa0, 0, 0x01, 0x86, 0xa0,
                                  8,    0,   0,   0,   0, 0, 0, 0};
  std::ofstream(seq / "left" / "000001.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(header), sizeof header);
  const CommandResult r =
      omnistereo("run --input " + seq.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("left/000001.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("100000x100000"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2 frames processed, 1 skipped"), std::string::npos) << r.output;
}

// A NaN or infinite intrinsic ran to exit 0 with every frame empty.
TEST(HostileInputCli, ImplausibleRigIsAnError) {
  const fs::path dir = fresh_dir("hostile_rig");
  const fs::path seq = dir / "seq";
  fs::copy(small_sequence(), seq, fs::copy_options::recursive);
  std::ifstream in(seq / "rig.yaml");
  std::string rig((std::istreambuf_iterator<char>(in)), {});
  in.close();
  const std::size_t p = rig.find("fx: ");
  rig.replace(p, rig.find('\n', p) - p, "fx: .inf");
  std::ofstream(seq / "rig.yaml") << rig;
  const CommandResult r =
      omnistereo("run --input " + seq.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cameras[0].fx"), std::string::npos) << r.output;
}

// /dev/zero as --pred was read without limit and evaluate exited 0.
TEST(HostileInputCli, DeviceAsPredictionsIsAnError) {
  const CommandResult r =
      omnistereo("evaluate --gt " + small_sequence().string() + " --pred /dev/zero --report " +
                 (fresh_dir("hostile_eval") / "r.json").string());
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("a character device"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace omni::test
