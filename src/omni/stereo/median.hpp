#pragma once
// 3x3 and 5x5 median filters on float images with replicated borders: cv::medianBlur's result,
// bit for bit (a median is one of its inputs, whatever the method), at about a third of its work.
//
// Each column of the window is sorted once per row and shared by the K pixels that see it; the
// median of the K x K window is then the median of the few entries of the column-sorted window
// that can still be it (13 of 25 for 5x5, 3 of 9 for 3x3), picked by a pruned min/max network.
#include <opencv2/core.hpp>

namespace omni {

// Rows [y0, y1) of out (created CV_32FC1 of in's size if it is not) = the ksize x ksize median of
// in (CV_32FC1, no NaN) with replicated borders, reading the rows of in around them. ksize 3 or 5.
// Different row ranges may run in parallel on the same out.
void median_blur_rows(const cv::Mat& in, cv::Mat& out, int ksize, int y0, int y1);

}  // namespace omni
