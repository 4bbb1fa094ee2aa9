// PFM files that must be clear errors (issue 14): a header of 100000 x 100000 tried a 40 GB
// allocation, /dev/zero was read without limit.
#include "omni/stereo/disparity_io.hpp"

#include <gtest/gtest.h>

#include "omni/core/error.hpp"

namespace omni {
namespace {

std::string pfm_error(const std::string& bytes) {
  try {
    parse_pfm(bytes, "d.pfm");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(PfmInput, HugeHeaderIsRefusedBeforeAllocating) {
  const std::string e = pfm_error("Pf\n100000 100000\n-1\n" + std::string(64, '\0'));
  EXPECT_NE(e.find("d.pfm"), std::string::npos) << e;
  EXPECT_NE(e.find("16384"), std::string::npos) << e;
  // Within the side limit but larger than the bytes there: checked against the real size.
  const std::string short_data = pfm_error("Pf\n10000 10000\n-1\n" + std::string(64, '\0'));
  EXPECT_NE(short_data.find("a file of"), std::string::npos) << short_data;
}

TEST(PfmInput, ValidSmallFileReadsAndBadHeadersAreNamed) {
  std::string bytes = "Pf\n2 1\n-1\n";
  const float v[2] = {1.5f, 2.5f};
  bytes.append(reinterpret_cast<const char*>(v), sizeof v);
  const cv::Mat m = parse_pfm(bytes, "d.pfm");
  ASSERT_EQ(m.cols, 2);
  EXPECT_FLOAT_EQ(m.at<float>(0, 1), 2.5f);
  EXPECT_NE(pfm_error("P6\n2 1\n-1\n").find("'Pf'"), std::string::npos);
  EXPECT_NE(pfm_error("Pf\n2 1\nnan\n").find("scale"), std::string::npos);
  EXPECT_NE(pfm_error(std::string(1000, 'P')).find("header"), std::string::npos);
  try {
    read_pfm("/dev/zero");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a character device"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace omni
