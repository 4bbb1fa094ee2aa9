#include "omni/io/recording.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "omni/core/error.hpp"
#include "omni/core/testing.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

void touch_image(const fs::path& p) {
  cv::imwrite(p.string(), cv::Mat(4, 4, CV_8U, cv::Scalar(7)));
}

TEST(Recording, FileNamesGiveTheCaptureTimes) {
  const fs::path dir = testing::fresh_temp_dir("io_recording_names");
  touch_image(dir / "1700000000200000000.png");
  touch_image(dir / "1700000000100000000.png");
  touch_image(dir / "left_1700000000.3.png");  // a decimal: seconds
  std::ofstream(dir / "notes.txt") << "not an image";
  const std::vector<TimedImage> ims = list_timed_images(dir, {});
  ASSERT_EQ(ims.size(), 3u);
  EXPECT_EQ(ims[0].timestamp_ns, 1700000000100000000LL);  // sorted by time
  EXPECT_EQ(ims[1].timestamp_ns, 1700000000200000000LL);
  EXPECT_EQ(ims[2].timestamp_ns, 1700000000300000000LL);
  EXPECT_EQ(ims[2].path.filename(), "left_1700000000.3.png");

  const fs::path ms = testing::fresh_temp_dir("io_recording_ms");
  touch_image(ms / "frame_40.png");
  touch_image(ms / "frame_80.png");
  const std::vector<TimedImage> in_ms = list_timed_images(ms, {"ms"});
  EXPECT_EQ(in_ms[1].timestamp_ns, 80'000'000);
}

TEST(Recording, BadNamesAndFoldersAreNamed) {
  const fs::path dir = testing::fresh_temp_dir("io_recording_bad");
  const auto message = [](auto f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { list_timed_images(dir / "nope", {}); }).find("no such folder"), std::string::npos);
  EXPECT_NE(message([&] { list_timed_images(dir, {}); }).find("no image file"), std::string::npos);
  touch_image(dir / "snapshot.png");
  EXPECT_NE(message([&] { list_timed_images(dir, {}); }).find("snapshot.png"), std::string::npos);
  fs::remove(dir / "snapshot.png");
  touch_image(dir / "a_100.png");
  touch_image(dir / "b_100.png");
  EXPECT_NE(message([&] { list_timed_images(dir, {}); }).find("same time"), std::string::npos);
  EXPECT_NE(message([&] { list_timed_images(dir, {"minutes"}); }).find("--time-unit"), std::string::npos);
}

TEST(Recording, PairsByNearestTimeWithinTheSkew) {
  // Right camera 2 ms late, one right frame dropped (at 200), one extra left frame far away.
  const std::vector<std::int64_t> left = {0, 100, 200, 300, 1000};
  const std::vector<std::int64_t> right = {2, 102, 302, 305};
  const StereoPairing p = pair_by_time(left, right, 10);
  ASSERT_EQ(p.pairs.size(), 3u);
  EXPECT_EQ(p.pairs[0], (std::pair<std::size_t, std::size_t>{0, 0}));
  EXPECT_EQ(p.pairs[1], (std::pair<std::size_t, std::size_t>{1, 1}));
  EXPECT_EQ(p.pairs[2], (std::pair<std::size_t, std::size_t>{3, 2}));  // 302 is nearer than 305
  EXPECT_EQ(p.left_unpaired, 2u);   // 200 (nothing near) and 1000
  EXPECT_EQ(p.right_unpaired, 1u);  // 305
  EXPECT_EQ(p.worst_skew_ns, 2);
  EXPECT_TRUE(pair_by_time(left, right, 1).pairs.empty());
}

TEST(Recording, VideoFramesDecodeAsGrayWithTimes) {
  const fs::path dir = testing::fresh_temp_dir("io_recording_video");
  const fs::path video = dir / "clip.avi";
  cv::VideoWriter w(video.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 20.0,
                    cv::Size(64, 48));
  ASSERT_TRUE(w.isOpened());
  for (int k = 0; k < 3; ++k) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 * k, 40 * k, 40 * k)));
  w.release();
  VideoFrames frames(video, "--left");
  EXPECT_NEAR(frames.fps(), 20.0, 1e-6);
  cv::Mat gray;
  std::int64_t t = -1;
  std::vector<std::int64_t> times;
  while (frames.next(gray, t)) {
    EXPECT_EQ(gray.type(), CV_8UC1);
    EXPECT_EQ(gray.size(), cv::Size(64, 48));
    times.push_back(t);
  }
  EXPECT_EQ(times, (std::vector<std::int64_t>{0, 50'000'000, 100'000'000}));
  EXPECT_THROW(VideoFrames(dir / "none.avi", "--left"), Error);
  std::ofstream(dir / "junk.avi") << "not a video";
  EXPECT_THROW(VideoFrames(dir / "junk.avi", "--left"), Error);
}

}  // namespace
}  // namespace omni
