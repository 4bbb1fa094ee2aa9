#pragma once
// Disparity files and pictures: PFM (Middlebury's format: float32 disparities in pixels, +inf
// where invalid; docs/formats.md) and a colour PNG for looking at.
#include <opencv2/core.hpp>
#include <string>

namespace omni {

// Writes a CV_32FC1 image as little-endian PFM ("Pf", rows bottom to top). Throws omni::Error
// naming the path when it cannot be written.
void write_pfm(const std::string& path, const cv::Mat& image);
// The bytes write_pfm writes (to write them some other way, e.g. atomically).
std::string encode_pfm(const cv::Mat& image);
// Reads a single-channel PFM (either endianness). Throws omni::Error naming the path and what is
// wrong (missing, bad header, truncated).
// The file must be a regular file; its header's width and height are at most
// limits::kMaxImageSide and must fit in the file's actual size.
cv::Mat read_pfm(const std::string& path);
// read_pfm on bytes already read; path names them in errors.
cv::Mat parse_pfm(const std::string& bytes, const std::string& path);

// Colour picture of a disparity map: 0..max_disparity on a TURBO colour map, invalid black.
cv::Mat colorize_disparity(const cv::Mat& disparity, double max_disparity);

// Fraction of finite disparities in [0, 1].
double valid_fraction(const cv::Mat& disparity);

}  // namespace omni
