#pragma once
// Image inputs of the commands that read pictures (disparity, stereo, run): a gray image that
// names its file and flag when unreadable, and the optional valid-pixel masks a user gives on top
// of the rig's own (image circle, ego-body box): non-zero = usable, zero = masked out (a mirror,
// a mast, a part of the body the box does not model). Masked pixels are set to 0 (black) before
// matching, as `stereo --mask` has always done, so that they yield no confident match.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "command.hpp"
#include "omni/core/error.hpp"

namespace omni::cli {

inline cv::Mat load_gray(const std::string& path, const char* field) {
  cv::Mat im = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (im.empty()) throw Error(path, field, "a readable image file");
  return im;
}

// One mask per camera; an empty mask masks nothing.
class ImageMasks {
 public:
  ImageMasks() = default;
  // `both` applies to either camera unless `left` / `right` names that camera's own file.
  ImageMasks(const std::string& both, const std::string& left, const std::string& right) {
    const auto load = [](const std::string& own, const char* own_flag, const std::string& shared,
                         std::string& path, std::string& flag) {
      path = own.empty() ? shared : own;
      flag = own.empty() ? "--mask" : own_flag;
      return path.empty() ? cv::Mat() : load_gray(path, flag.c_str());
    };
    masks_[0] = load(left, "--mask-left", both, paths_[0], flags_[0]);
    masks_[1] = load(right, "--mask-right", both, paths_[1], flags_[1]);
  }

  bool empty() const { return masks_[0].empty() && masks_[1].empty(); }

  // Zeroes the masked pixels of camera `side` (0 = left, 1 = right) in place; an image of another
  // size than its mask is bad input naming the mask's file and flag.
  void apply(int side, cv::Mat& image) const {
    const cv::Mat& m = masks_[side];
    if (m.empty()) return;
    check_size(side, image.size());
    image.setTo(0, m == 0);
  }

  // Throws unless camera `side`'s mask, when given, has this image size.
  void check_size(int side, cv::Size size) const {
    const cv::Mat& m = masks_[side];
    if (m.empty() || m.size() == size) return;
    throw Error(paths_[side], flags_[side],
                "a mask of the images' size (" + std::to_string(size.width) + "x" +
                    std::to_string(size.height) + ")",
                std::to_string(m.cols) + "x" + std::to_string(m.rows));
  }

 private:
  cv::Mat masks_[2];
  std::string paths_[2], flags_[2];
};

// --mask, --mask-left and --mask-right, as run and stereo take them (ImageMasks' arguments).
inline void add_mask_options(CLI::App& app, std::string& both, std::string& left, std::string& right) {
  app.add_option("--mask", both,
                 "Valid-pixel mask image (non-zero = usable) for both cameras, on top of the rig's "
                 "image circle and ego body")
      ->check(kExistingPath);
  app.add_option("--mask-left", left, "The left camera's own mask (instead of --mask)")->check(kExistingPath);
  app.add_option("--mask-right", right, "The right camera's own mask (instead of --mask)")->check(kExistingPath);
}

}  // namespace omni::cli
