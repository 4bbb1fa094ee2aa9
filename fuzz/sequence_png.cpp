// PNG loading through the sequence reader: a 32x32 sequence whose left image of frame 0 is the
// input (the right one a valid image), read by SequenceReader::load.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_util.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/io/sequence.hpp"

namespace {
const std::filesystem::path& sequence_dir() {
  static const std::filesystem::path dir = [] {
    const auto d = omni::fuzz::temp_dir() / "seq";
    std::filesystem::create_directories(d / "left");
    std::filesystem::create_directories(d / "right");
    omni::DefaultRigOptions o;
    o.image_size = 32;
    omni::write_rig(omni::default_forklift_rig(o), (d / "rig.yaml").string());
    std::FILE* f = std::fopen((d / "frames.csv").c_str(), "w");
    std::fputs("index,timestamp_ns,x,y,z,qw,qx,qy,qz\n0,0,0,0,0,1,0,0,0\n", f);
    std::fclose(f);
    cv::imwrite((d / "right" / "000000.png").string(), cv::Mat(32, 32, CV_8U, cv::Scalar(7)));
    return d;
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const omni::SequenceReader seq(sequence_dir());
  const std::string path = (sequence_dir() / "left" / "000000.png").string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    seq.load(0);
  } catch (const omni::Error&) {
  }
  return 0;
}
