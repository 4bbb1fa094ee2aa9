#include "omni/io/sequence.hpp"

#include <gtest/gtest.h>

#include "omni/core/testing.hpp"

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "omni/core/error.hpp"
#include "omni/io/ground_truth.hpp"
#include "omni/io/output_file.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  return testing::fresh_temp_dir("io_" + name) / "seq";
}

TEST(Sequence, WriteThenReadRoundTripsFramesAndImages) {
  DefaultRigOptions ro;
  ro.image_size = 64;
  const Rig rig = default_forklift_rig(ro);
  const fs::path dir = temp_dir("roundtrip");
  {
    SequenceWriter w(dir, rig);
    for (int i = 0; i < 3; ++i) {
      cv::Mat img(64, 64, CV_8U, cv::Scalar(10 * i));
      w.write({i, i * 100'000'000LL, Rigid3::from_axis_angle({0, 0, 1}, 0.1 * i, {double(i), 2, 0})},
              {img, img});
    }
  }
  EXPECT_THROW(SequenceWriter(dir, rig), Error);  // never overwrites without asking
  SequenceReader r(dir);
  ASSERT_EQ(r.frames().size(), 3u);
  EXPECT_EQ(r.frames()[2].timestamp_ns, 200'000'000LL);
  EXPECT_TRUE(r.frames()[2].world_from_vehicle.is_approx(
      Rigid3::from_axis_angle({0, 0, 1}, 0.2, {2, 2, 0}), 1e-8));
  EXPECT_EQ(r.load(1).left.at<unsigned char>(5, 5), 10);
  EXPECT_NEAR(r.rig().baseline(), 0.30, 1e-12);
}

TEST(Sequence, BadLinesAreSkippedAndMissingImagesNamed) {
  DefaultRigOptions ro;
  ro.image_size = 32;
  const fs::path dir = temp_dir("bad");
  {
    SequenceWriter w(dir, default_forklift_rig(ro));
    cv::Mat img(32, 32, CV_8U, cv::Scalar(1));
    w.write({0, 0, {}}, {img, img});
    w.write({1, 1, {}}, {img, img});
  }
  std::ofstream(dir / "frames.csv", std::ios::app) << "2,abc,0,0,0,1,0,0,0\n3,3,0,0,0,1,0,0,0\n";
  fs::remove(dir / "right" / "000001.png");
  SequenceReader r(dir);
  EXPECT_EQ(r.frames().size(), 3u);
  ASSERT_EQ(r.bad_lines().size(), 1u);
  EXPECT_NE(r.bad_lines()[0].find("frames.csv:4"), std::string::npos) << r.bad_lines()[0];
  try {
    r.load(1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("right/000001.png"), std::string::npos) << e.what();
  }
}

// A symbolic link loop in place of an image is an error of that frame (omni::Error naming it),
// not a std::filesystem error that would stop a whole run.
TEST(Sequence, SymlinkLoopIsAnErrorOfThatFrame) {
  DefaultRigOptions ro;
  ro.image_size = 32;
  const fs::path dir = temp_dir("loop");
  {
    SequenceWriter w(dir, default_forklift_rig(ro));
    cv::Mat img(32, 32, CV_8U, cv::Scalar(1));
    w.write({0, 0, {}}, {img, img});
    w.write({1, 1, {}}, {img, img});
  }
  fs::remove(dir / "left" / "000000.png");
  fs::create_symlink("000000.png", dir / "left" / "000000.png");  // points at itself
  SequenceReader r(dir);
  try {
    r.load(0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left/000000.png"), std::string::npos) << e.what();
  }
  EXPECT_EQ(r.load(1).left.rows, 32);
}

// The writer's folders and files are never written through a link.
TEST(Sequence, WriterNeverWritesThroughASymlink) {
  DefaultRigOptions ro;
  ro.image_size = 32;
  const fs::path dir = temp_dir("writer_links");
  fs::create_directories(dir / "outside");
  fs::create_directories(dir / "seq");
  fs::create_directory_symlink(dir / "outside", dir / "seq" / "left");
  EXPECT_THROW(SequenceWriter(dir / "seq", default_forklift_rig(ro), true), WriteError);
  fs::remove(dir / "seq" / "left");
  std::ofstream(dir / "outside" / "precious") << "keep";
  fs::create_symlink(dir / "outside" / "precious", dir / "seq" / "frames.csv");
  {
    SequenceWriter w(dir / "seq", default_forklift_rig(ro), true);
    cv::Mat img(32, 32, CV_8U, cv::Scalar(1));
    w.write({0, 0, {}}, {img, img});
  }
  EXPECT_EQ(fs::file_size(dir / "outside" / "precious"), 4u);
  EXPECT_EQ(SequenceReader(dir / "seq").frames().size(), 1u);
}

TEST(Sequence, FramesWithoutPosesAreRead) {
  DefaultRigOptions ro;
  ro.image_size = 32;
  const fs::path dir = temp_dir("nopose");
  {
    SequenceWriter w(dir, default_forklift_rig(ro));
    cv::Mat img(32, 32, CV_8U, cv::Scalar(1));
    w.write({0, 0, {}}, {img, img});
  }
  std::ofstream(dir / "frames.csv") << "index,timestamp_ns\n0,0\n1,100000000\n2,0,0,0,0,1,0,0,0\n";
  SequenceReader r(dir);
  ASSERT_EQ(r.frames().size(), 2u);
  EXPECT_FALSE(r.frames()[1].has_pose);
  EXPECT_EQ(r.frames()[1].timestamp_ns, 100'000'000);
  EXPECT_TRUE(r.frames()[1].world_from_vehicle.is_approx(Rigid3::identity()));
  ASSERT_EQ(r.bad_lines().size(), 1u);  // a pose on a line of a pose-less file
  std::ofstream(dir / "frames.csv") << "index,timestamp_ns,x\n0,0,1\n";
  EXPECT_THROW(SequenceReader{dir}, Error);
}

TEST(GroundTruth, JsonRoundTripAndFieldErrors) {
  GtFrame f;
  f.frame = 4;
  f.timestamp_ns = 123;
  GtObject o;
  o.id = 9;
  o.cls = ObjectClass::kPedestrian;
  o.cuboid = {{1, 2, 0.9}, {0.5, 0.5, 1.8}, 0.4};
  o.visible_left = 0.75;
  o.image_box_left = RotatedBox{{100, 200}, {30, 60}, 12};
  f.objects.push_back(o);
  const GtFrame back = gt_frame_from_json(to_json(f), "x");
  ASSERT_EQ(back.objects.size(), 1u);
  EXPECT_EQ(back.objects[0].cls, ObjectClass::kPedestrian);
  EXPECT_DOUBLE_EQ(back.objects[0].cuboid.yaw, 0.4);
  EXPECT_DOUBLE_EQ(back.objects[0].image_box_left->angle_deg, 12);
  auto j = to_json(f);
  j["objects"][0]["class"] = "cat";
  try {
    gt_frame_from_json(j, "gt.jsonl:1");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("objects[0].class"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace omni
