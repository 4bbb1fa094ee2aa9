#pragma once
// Simulator ground-truth images (docs/formats.md, "Sequences"):
//   gt/depth_left/NNNNNN.tiff, gt/depth_right/...    32-bit float TIFF, metres along each pixel's
//                                                    ray from the optical centre; 0 = no surface
//   gt/instance_left/NNNNNN.png, gt/instance_right/  16-bit PNG: 0 = floor, ceiling or outside the
//                                                    field of view, 65535 = the ego vehicle, other
//                                                    values = the object ids of gt/objects.jsonl
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "omni/camera/rig.hpp"

namespace omni {

inline constexpr std::uint16_t kGtInstanceEgo = 65535;

// "gt/depth_left/000012.tiff" and "gt/instance_right/000012.png", relative to the sequence folder.
std::filesystem::path gt_depth_path(Side side, std::int64_t index);
std::filesystem::path gt_instance_path(Side side, std::int64_t index);

// Write (creating folders) or read one image; errors name the file.
void write_depth_image(const std::filesystem::path& path, const cv::Mat& depth_m);      // CV_32F
void write_instance_image(const std::filesystem::path& path, const cv::Mat& instance);  // CV_16U
cv::Mat read_depth_image(const std::filesystem::path& path);                            // CV_32F
cv::Mat read_instance_image(const std::filesystem::path& path);                         // CV_16U

}  // namespace omni
