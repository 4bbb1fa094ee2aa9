#include "omni/camera/rig_io.hpp"

#include <gtest/gtest.h>

#include "omni/core/testing.hpp"

#include <filesystem>
#include <fstream>
#include <regex>

#include "omni/core/error.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

std::string temp(const std::string& name) {
  static const fs::path dir = testing::fresh_temp_dir("rig_io");
  return (dir / name).string();
}

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(RigIo, WriteReadRoundTripAndOpenCvReadsIt) {
  DefaultRigOptions o;
  o.k = {0.01, -0.002, 0.0003, 0};
  const Rig rig = default_forklift_rig(o);
  const std::string path = temp("rig.yaml");
  write_rig(rig, path);
  const Rig back = read_rig(path);
  EXPECT_NEAR(back.left().model.fx(), rig.left().model.fx(), 1e-9);
  EXPECT_NEAR(back.right().model.k()[1], -0.002, 1e-15);
  EXPECT_TRUE(back.right().vehicle_from_camera.is_approx(rig.right().vehicle_from_camera, 1e-12));
  EXPECT_NEAR(back.body().size.z(), rig.body().size.z(), 1e-12);
  cv::FileStorage fs(path, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_DOUBLE_EQ(double(fs["cameras"][1]["fov_deg"]), 190.0);
}

std::string error_after(const std::string& from, const std::string& to) {
  const std::string path = temp("bad.yaml");
  write_rig(default_forklift_rig(), path);
  const std::string text = std::regex_replace(slurp(path), std::regex(from), to,
                                              std::regex_constants::format_first_only);
  std::ofstream(path) << text;
  try {
    read_rig(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RigIo, MissingFieldsAndWrongTypesNameTheField) {
  const std::string missing = error_after(" *fx: [^\\n]*\\n", "");
  EXPECT_NE(missing.find("cameras[0].fx': expected a number, got nothing"), std::string::npos)
      << missing;
  EXPECT_NE(error_after("fy: [^\\n]*\\n", "fy: banana\n").find("cameras[0].fy"), std::string::npos);
  EXPECT_NE(error_after("image_size: [^\\n]*\\n", "image_size: [ 1024 ]\n").find("image_size"),
            std::string::npos);
  EXPECT_NE(error_after("kannala_brandt", "pinhole").find("'kannala_brandt'"), std::string::npos);
  EXPECT_THROW(read_rig(temp("does-not-exist.yaml")), Error);
}

// write_kalibr_camchain writes what import_kalibr_camchain reads: the same intrinsics and the
// same relative pose; the mounting comes from the caller again.
TEST(RigIo, KalibrCamchainRoundTrips) {
  DefaultRigOptions o;
  o.k = {0.02, -0.004, 0.001, -0.0002};
  const Rig rig = default_forklift_rig(o);
  const std::string path = temp("written_camchain.yaml");
  write_kalibr_camchain(rig, path);
  const Rig back = import_kalibr_camchain(path, rig.left().vehicle_from_camera, rig.left().model.fov_deg(),
                                          rig.body());
  for (const Side s : {Side::kLeft, Side::kRight}) {
    const Fisheye &a = rig.camera(s).model, &b = back.camera(s).model;
    EXPECT_DOUBLE_EQ(a.fx(), b.fx());
    EXPECT_DOUBLE_EQ(a.cy(), b.cy());
    EXPECT_EQ(a.width(), b.width());
    for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(a.k()[i], b.k()[i]);
    EXPECT_TRUE(back.camera(s).vehicle_from_camera.is_approx(rig.camera(s).vehicle_from_camera, 1e-12));
  }
}

TEST(RigIo, ImportsKalibrCamchain) {
  const std::string path = temp("camchain.yaml");
  std::ofstream(path) << R"(cam0:
  camera_model: pinhole
  intrinsics: [300.0, 301.0, 512.0, 510.0]
  distortion_model: equidistant
  distortion_coeffs: [0.01, -0.002, 0.0003, 0.0]
  resolution: [1024, 1024]
cam1:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.30]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  intrinsics: [299.0, 300.0, 511.0, 512.0]
  distortion_model: equidistant
  distortion_coeffs: [0.01, -0.002, 0.0003, 0.0]
  resolution: [1024, 1024]
)";
  const Rig mount = default_forklift_rig();
  const Rig rig = import_kalibr_camchain(path, mount.left().vehicle_from_camera);
  EXPECT_NEAR(rig.baseline(), 0.30, 1e-12);
  EXPECT_NEAR(rig.right().model.fx(), 299.0, 1e-12);
  EXPECT_TRUE(rig.right().vehicle_from_camera.is_approx(mount.right().vehicle_from_camera, 1e-9));
  EXPECT_TRUE(rig.right_from_left().translation().isApprox(Eigen::Vector3d(-0.30, 0, 0), 1e-12));
  std::ofstream(path) << "cam0: {camera_model: omni}\ncam1: {}\n";
  try {
    import_kalibr_camchain(path, Rigid3());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cam0.camera_model"), std::string::npos) << e.what();
  }
}

TEST(Rig, DefaultRigGeometryAndBodyMask) {
  const Rig rig = default_forklift_rig();
  EXPECT_NEAR(rig.baseline(), 0.30, 1e-12);
  // The ground point straight below the left camera projects to the image centre.
  const Eigen::Vector3d below = rig.left().vehicle_from_camera.inverse() * Eigen::Vector3d(0, 0.15, 0);
  EXPECT_NEAR(rig.left().model.project(below).pixel.x(), 511.5, 1e-9);
  // Forward (+x) is the top of the image, the vehicle's right (-y) the image's right.
  const Eigen::Vector2d fwd = rig.left().model.project(rig.left().vehicle_from_camera.inverse() * Eigen::Vector3d(5, 0.15, 0)).pixel;
  const Eigen::Vector2d rgt = rig.left().model.project(rig.left().vehicle_from_camera.inverse() * Eigen::Vector3d(0, -5, 0)).pixel;
  EXPECT_LT(fwd.y(), 400);
  EXPECT_GT(rgt.x(), 600);
  const cv::Mat mask = rig.body_mask(Side::kLeft);
  EXPECT_EQ(mask.at<unsigned char>(511, 511), 255);  // the body is right below the cameras
  EXPECT_EQ(mask.at<unsigned char>(60, 511), 0);     // far ahead is free
  const double body_fraction = cv::countNonZero(mask) / double(mask.total());
  EXPECT_GT(body_fraction, 0.02);
  EXPECT_LT(body_fraction, 0.5);
}

// Issue 14: a rig with fx .inf, 1e-300 or 1e300, or cx or distortion NaN was accepted (exit 0,
// every frame empty); a NaN translation was later blamed on "baseline 0".
TEST(RigIo, ImplausibleIntrinsicsAndExtrinsicsNameTheField) {
  for (const char* fx : {".inf", "1e-300", "1e300", ".nan"}) {
    const std::string e = error_after("fx: [^\\n]*\\n", std::string("fx: ") + fx + "\n");
    EXPECT_NE(e.find("cameras[0].fx"), std::string::npos) << fx << ": " << e;
  }
  const std::string cx = error_after("cx: [^\\n]*\\n", "cx: .nan\n");
  EXPECT_NE(cx.find("cameras[0].cx"), std::string::npos) << cx;
  const std::string k = error_after("distortion: \\[ [^,]*,", "distortion: [ .nan,");
  EXPECT_NE(k.find("cameras[0].distortion"), std::string::npos) << k;
  const std::string t = error_after("1.4999999999999999e-01", ".nan");
  EXPECT_NE(t.find("cameras[0].vehicle_from_camera"), std::string::npos) << t;
  EXPECT_EQ(t.find("baseline"), std::string::npos) << t;
  EXPECT_NE(error_after("fov_deg: [^\\n]*\\n", "fov_deg: .nan\n").find("fov_deg"),
            std::string::npos);
}

// Issue 14: image_size [100000, 100000] passed and Rig::valid_mask allocated without end.
TEST(RigIo, ImageSizeIsBounded) {
  const std::string e = error_after("image_size: [^\\n]*\\n", "image_size: [ 100000, 100000 ]\n");
  EXPECT_NE(e.find("cameras[0].image_size"), std::string::npos) << e;
  EXPECT_NE(e.find("16384"), std::string::npos) << e;
  EXPECT_NE(error_after("image_size: [^\\n]*\\n", "image_size: [ 1e300, 5 ]\n").find("image_size"),
            std::string::npos);
}

// Issue 14: a rig.yaml nested 50,000 levels overflowed OpenCV FileStorage's recursive parser.
TEST(RigIo, DeeplyNestedRigIsAnError) {
  const std::string path = temp("deep.yaml");
  std::ofstream(path) << "%YAML:1.0\n---\nformat_version: " << std::string(50'000, '[') << "1"
                      << std::string(50'000, ']') << "\n";
  try {
    read_rig(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nesting of at most 64"), std::string::npos) << e.what();
  }
  // A matrix claiming a huge size is refused before OpenCV allocates it.
  const std::string big = error_after("rows: 4", "rows: 100000");
  EXPECT_NE(big.find("vehicle_from_camera"), std::string::npos) << big;
}

TEST(RigIo, RigThatIsNotARegularFileIsNamed) {
  try {
    read_rig("/dev/zero");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a character device"), std::string::npos) << e.what();
  }
}

std::string kalibr_error(const std::string& resolution, const std::string& intrinsics) {
  const std::string path = temp("camchain_bad.yaml");
  std::ofstream(path) << "cam0:\n  camera_model: pinhole\n  intrinsics: " << intrinsics
                      << "\n  distortion_model: equidistant\n  distortion_coeffs: [0, 0, 0, 0]\n"
                      << "  resolution: " << resolution << "\ncam1:\n  camera_model: pinhole\n"
                      << "  intrinsics: [300, 300, 512, 512]\n  distortion_model: equidistant\n"
                      << "  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [1024, 1024]\n"
                      << "  T_cn_cnm1: [[1, 0, 0, -0.3], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n";
  try {
    import_kalibr_camchain(path, default_forklift_rig().left().vehicle_from_camera);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Issue 14: a Kalibr resolution of 100000 x 100000 passed; alias bombs and deep nesting in the
// camchain must be clear errors too.
TEST(RigIo, KalibrResolutionIntrinsicsAndNestingAreChecked) {
  EXPECT_EQ(kalibr_error("[1024, 1024]", "[300, 300, 512, 512]"), "");
  EXPECT_NE(kalibr_error("[100000, 100000]", "[300, 300, 512, 512]").find("cam0.resolution"),
            std::string::npos);
  EXPECT_NE(kalibr_error("[1024, 1024]", "[.inf, 300, 512, 512]").find("cam0.intrinsics"),
            std::string::npos);
  EXPECT_NE(kalibr_error("[1024, 1024]", "[300, 300, .nan, 512]").find("cam0.intrinsics (cx)"),
            std::string::npos);
  const std::string deep = kalibr_error("[1024, 1024]", std::string(50'000, '['));
  EXPECT_NE(deep.find("nesting of at most"), std::string::npos) << deep;
  const std::string path = temp("camchain_map.yaml");
  std::ofstream(path) << "cam0: {camera_model: {a: 1}}\ncam1: {}\n";
  EXPECT_THROW(import_kalibr_camchain(path, Rigid3()), Error);
}

// Found by fuzz_rig_yaml: OpenCV threw std::length_error on this text, and a root that is a list
// made the node lookup assert (cv::Exception); both escaped the reader.
TEST(RigIo, FuzzFindingsAreErrors) {
  // "%YAML:1.\n---!: []}\n-" made OpenCV's YAML parser loop for ever (fuzz_rig_yaml timeout):
  // YAML is vetted with yaml-cpp first. A NUL byte ends the text for OpenCV: refused.
  for (const std::string& text :
       {std::string("%YAML:1.\n{6:5, :"), std::string("%YAML:1.\n-"),
        std::string("%YAML:1.0\n---\n- 1\n- 2\n"), std::string("%YAML:1.\n---!: []}\n-"),
        std::string("%YAML:1.0\nformat_version: 1\0\n", 29)}) {
    try {
      parse_rig(text, "rig.yaml");
      ADD_FAILURE() << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("rig.yaml"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace omni
