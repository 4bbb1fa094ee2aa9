#include "omni/rectify/rectifier.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstring>
#include <smmintrin.h>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"

namespace omni {

namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;

// The bilinear weights of fraction index a = fy * 32 + fx: w00, w01, w10, w11, at 14 bits (half
// of cv::remap's 15: all its weights are multiples of 32, so (sum w p + 2^14) >> 15 equals
// (sum (w / 2) p + 2^13) >> 14, and the largest, 2^14, fits the int16 that pmaddwd multiplies).
struct RemapWeights {
  std::array<std::array<std::int16_t, 4>, 1024> w;
  RemapWeights() {
    for (int a = 0; a < 1024; ++a) {
      const int fx = a & 31, fy = a >> 5;
      w[std::size_t(a)] = {std::int16_t((32 - fx) * (32 - fy) * 16),
                           std::int16_t(fx * (32 - fy) * 16), std::int16_t((32 - fx) * fy * 16),
                           std::int16_t(fx * fy * 16)};
    }
  }
};
const RemapWeights& remap_weights() {
  static const RemapWeights w;
  return w;
}

// One pixel, taps outside the image 0 (the reference and the SIMD kernel's border pixels).
inline std::uint8_t remap_pixel(const cv::Mat& src, int sx, int sy, int a) {
  const int fx = a & 31, fy = a >> 5;
  const int w[4] = {(32 - fx) * (32 - fy) * 32, fx * (32 - fy) * 32, (32 - fx) * fy * 32,
                    fx * fy * 32};
  int v = 0;
  for (int k = 0; k < 4; ++k) {
    const int x = sx + (k & 1), y = sy + (k >> 1);
    if (x >= 0 && y >= 0 && x < src.cols && y < src.rows) v += src.at<std::uint8_t>(y, x) * w[k];
  }
  return std::uint8_t((v + (1 << 14)) >> 15);
}
}  // namespace

void remap_linear_u8_scalar(const cv::Mat& src, const cv::Mat& xy, const cv::Mat& frac,
                            cv::Mat& dst) {
  dst.create(xy.size(), CV_8UC1);
  for (int v = 0; v < xy.rows; ++v) {
    const std::int16_t* m = xy.ptr<std::int16_t>(v);
    const std::uint16_t* f = frac.ptr<std::uint16_t>(v);
    std::uint8_t* out = dst.ptr<std::uint8_t>(v);
    for (int u = 0; u < xy.cols; ++u) out[u] = remap_pixel(src, m[2 * u], m[2 * u + 1], f[u] & 1023);
  }
}

void remap_linear_u8(const cv::Mat& src, const cv::Mat& xy, const cv::Mat& frac, cv::Mat& dst) {
  OMNI_CHECK(src.type() == CV_8UC1 && xy.type() == CV_16SC2 && frac.type() == CV_16UC1 &&
             xy.size() == frac.size() && src.cols >= 2 && src.rows >= 2)
      << "an 8-bit image and fixed-point remap tables";
  dst.create(xy.size(), CV_8UC1);
  const auto& tab = remap_weights().w;
  const int step = int(src.step[0]);
  const std::uint8_t* base = src.data;
  // A pixel whose 2 x 2 taps are all inside: 0 <= sx < cols - 1, 0 <= sy < rows - 1.
  const __m128i lim = _mm_set1_epi32((src.rows - 1) << 16 | (src.cols - 1));
  const __m128i round = _mm_set1_epi32(1 << 13);
  for (int v = 0; v < xy.rows; ++v) {
    const std::int16_t* m = xy.ptr<std::int16_t>(v);
    const std::uint16_t* f = frac.ptr<std::uint16_t>(v);
    std::uint8_t* out = dst.ptr<std::uint8_t>(v);
    int u = 0;
    for (; u + 4 <= xy.cols; u += 4) {
      const __m128i p = _mm_loadu_si128(reinterpret_cast<const __m128i*>(m + 2 * u));  // x y x y
      // Inside: each 16-bit coordinate in [0, limit) (unsigned compare via min).
      const __m128i inside = _mm_cmpeq_epi16(
          _mm_min_epu16(p, _mm_sub_epi16(lim, _mm_set1_epi16(1))), p);
      if (_mm_movemask_epi8(inside) != 0xFFFF) {
        for (int k = 0; k < 4; ++k)
          out[u + k] = remap_pixel(src, m[2 * (u + k)], m[2 * (u + k) + 1], f[u + k] & 1023);
        continue;
      }
      // Offsets sy * step + sx of the 4 pixels.
      const __m128i off = _mm_add_epi32(_mm_mullo_epi32(_mm_srli_epi32(p, 16), _mm_set1_epi32(step)),
                                        _mm_and_si128(p, _mm_set1_epi32(0xFFFF)));
      alignas(16) int o[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(o), off);
      // Per pixel the two tap pairs (p00 p01, p10 p11), widened to 16 bits, and their weights.
      std::uint16_t top[4], bottom[4];
      for (int k = 0; k < 4; ++k) {
        std::memcpy(&top[k], base + o[k], 2);
        std::memcpy(&bottom[k], base + o[k] + step, 2);
      }
      std::uint64_t t8, b8;
      std::memcpy(&t8, top, 8);
      std::memcpy(&b8, bottom, 8);
      const __m128i pt = _mm_cvtepu8_epi16(_mm_cvtsi64_si128(std::int64_t(t8)));
      const __m128i pb = _mm_cvtepu8_epi16(_mm_cvtsi64_si128(std::int64_t(b8)));
      // Weights: w00 w01 of the 4 pixels (top taps), w10 w11 (bottom taps).
      const auto weights = [&](int k) {
        return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(tab[f[u + k] & 1023].data()));
      };
      const __m128i w01 = _mm_unpacklo_epi32(weights(0), weights(1));
      const __m128i w23 = _mm_unpacklo_epi32(weights(2), weights(3));
      const __m128i sum = _mm_add_epi32(
          _mm_add_epi32(_mm_madd_epi16(pt, _mm_unpacklo_epi64(w01, w23)),
                        _mm_madd_epi16(pb, _mm_unpackhi_epi64(w01, w23))),
          round);
      const __m128i r = _mm_srai_epi32(sum, 14);
      const int packed = _mm_cvtsi128_si32(_mm_packus_epi16(_mm_packs_epi32(r, r), r));
      std::memcpy(out + u, &packed, 4);
    }
    for (; u < xy.cols; ++u) out[u] = remap_pixel(src, m[2 * u], m[2 * u + 1], f[u] & 1023);
  }
}

void RectifyOptions::check() const {
  require(!angles_deg.empty() && angles_deg.size() <= 16, "angles_deg", "1 to 16 channel angles");
  for (std::size_t i = 0; i < angles_deg.size(); ++i) {
    require(angles_deg[i] > -90 && angles_deg[i] < 90, "angles_deg", "angles in (-90, 90) degrees");
    if (i > 0)
      require(angles_deg[i] > angles_deg[i - 1], "angles_deg", "strictly increasing angles");
  }
  require(along_fov_deg > 0 && along_fov_deg < 170, "along_fov_deg",
          "a field of view in (0, 170) deg");
  require(across_fov_deg > 0 && across_fov_deg < 170, "across_fov_deg",
          "a field of view in (0, 170) deg");
  require(width_px >= 64 && width_px <= 4096 && width_px % 16 == 0, "width_px",
          "a multiple of 16 in [64, 4096]");
}

MultiChannelRectifier::MultiChannelRectifier(const Rig& rig, const RectifyOptions& options)
    : rig_(rig), options_(options) {
  check_options(options_);
  const Rigid3 right_from_left = rig.right_from_left();
  const Eigen::Matrix3d r_rl = right_from_left.rotation();
  // The right optical centre in the left camera frame.
  const Eigen::Vector3d c_right = -(r_rl.transpose() * right_from_left.translation());
  const double baseline = c_right.norm();
  if (!(baseline > 1e-6)) throw Error("", "rig", "two cameras at distinct positions", "baseline 0");
  const Eigen::Vector3d e1 = c_right / baseline;
  const Eigen::Vector3d z_mean =
      (Eigen::Vector3d::UnitZ() + r_rl.transpose() * Eigen::Vector3d::UnitZ());
  Eigen::Vector3d e3 = z_mean - z_mean.dot(e1) * e1;
  if (e3.norm() < 1e-6) throw Error("", "rig", "optical axes not along the baseline");
  e3.normalize();
  const Eigen::Vector3d e2 = e3.cross(e1);
  Eigen::Matrix3d rect_from_left;
  rect_from_left.row(0) = e1.transpose();
  rect_from_left.row(1) = e2.transpose();
  rect_from_left.row(2) = e3.transpose();

  const double f = 0.5 * options_.width_px / std::tan(0.5 * options_.across_fov_deg * kDegToRad);
  int height = int(std::ceil(2.0 * f * std::tan(0.5 * options_.along_fov_deg * kDegToRad)));
  height = (height + 7) / 8 * 8;
  const Pinhole camera(options_.width_px, height, f, f, 0.5 * (options_.width_px - 1),
                       0.5 * (height - 1));

  const cv::Mat valid_left = rig.valid_mask(Side::kLeft);
  const cv::Mat valid_right = rig.valid_mask(Side::kRight);
  const std::size_t n = options_.angles_deg.size();
  channels_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    RectifiedChannel& ch = channels_[k];
    ch.angle_deg = options_.angles_deg[k];
    ch.camera = camera;
    ch.baseline_m = baseline;
    // rect_from_channel: the channel's axes in the rectified frame; its optical axis is
    // (0, -sin a, cos a), i.e. tilted towards -y by a.
    const Eigen::Matrix3d rect_from_channel =
        Eigen::AngleAxisd(ch.angle_deg * kDegToRad, Eigen::Vector3d::UnitX()).toRotationMatrix();
    ch.channel_from_left = rect_from_channel.transpose() * rect_from_left;
    ch.channel_from_right = ch.channel_from_left * r_rl.transpose();
    const Rigid3& vehicle_from_left = rig.left().vehicle_from_camera;
    ch.vehicle_from_channel =
        Rigid3(vehicle_from_left.rotation() * ch.channel_from_left.transpose(),
               vehicle_from_left.translation());

    // Remap tables: channel pixel centre -> ray -> fisheye pixel.
    cv::Mat mapl(height, camera.width(), CV_32FC2), mapr(height, camera.width(), CV_32FC2);
    const Eigen::Matrix3d left_from_channel = ch.channel_from_left.transpose();
    const Eigen::Matrix3d right_from_channel = ch.channel_from_right.transpose();
    const Fisheye& fl = rig.left().model;
    const Fisheye& fr = rig.right().model;
    ThreadPool::shared().parallel_for(0, std::size_t(height), [&](std::size_t b, std::size_t e) {
      for (int v = int(b); v < int(e); ++v) {
        auto* pl = mapl.ptr<cv::Vec2f>(v);
        auto* pr = mapr.ptr<cv::Vec2f>(v);
        for (int u = 0; u < camera.width(); ++u) {
          const Eigen::Vector3d ray((u - camera.cx()) / f, (v - camera.cy()) / f, 1.0);
          const Projection a = fl.project(left_from_channel * ray);
          const Projection c = fr.project(right_from_channel * ray);
          pl[u] = a.valid ? cv::Vec2f(float(a.pixel.x()), float(a.pixel.y())) : cv::Vec2f(-10, -10);
          pr[u] = c.valid ? cv::Vec2f(float(c.pixel.x()), float(c.pixel.y())) : cv::Vec2f(-10, -10);
        }
      }
    });
    cv::convertMaps(mapl, cv::noArray(), ch.map_left_xy, ch.map_left_frac, CV_16SC2);
    cv::convertMaps(mapr, cv::noArray(), ch.map_right_xy, ch.map_right_frac, CV_16SC2);
    cv::Mat vl, vr;
    cv::remap(valid_left, vl, mapl, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    cv::remap(valid_right, vr, mapr, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    cv::bitwise_and(vl, vr, ch.valid);
  }

  // Ownership: a row's tilt is angle + atan((cy - v) / f); it belongs to the channel whose angle
  // is nearest (midpoints between neighbours).
  for (std::size_t k = 0; k < n; ++k) {
    RectifiedChannel& ch = channels_[k];
    const double lo = k == 0 ? -1e9 : 0.5 * (options_.angles_deg[k - 1] + ch.angle_deg);
    const double hi = k + 1 == n ? 1e9 : 0.5 * (options_.angles_deg[k + 1] + ch.angle_deg);
    ch.own_row_begin = height;
    ch.own_row_end = 0;
    for (int v = 0; v < height; ++v) {
      const double tilt = ch.angle_deg + std::atan((camera.cy() - v) / f) / kDegToRad;
      // Rows go downwards while tilt decreases: the first owned row has tilt < hi.
      if (tilt < hi && tilt >= lo) {
        ch.own_row_begin = std::min(ch.own_row_begin, v);
        ch.own_row_end = std::max(ch.own_row_end, v + 1);
      }
    }
    if (ch.own_row_end <= ch.own_row_begin) ch.own_row_begin = ch.own_row_end = 0;
  }
}

void MultiChannelRectifier::rectify_one(const cv::Mat& fisheye, std::size_t channel, Side side,
                                        cv::Mat& out) const {
  OMNI_CHECK(channel < channels_.size()) << "channel " << channel;
  const RectifiedChannel& ch = channels_[channel];
  const cv::Mat& xy = side == Side::kLeft ? ch.map_left_xy : ch.map_right_xy;
  const cv::Mat& frac = side == Side::kLeft ? ch.map_left_frac : ch.map_right_frac;
  remap_linear_u8(fisheye, xy, frac, out);  // cv::remap's bits, a third of its work
}

void MultiChannelRectifier::rectify(const cv::Mat& left_fisheye, const cv::Mat& right_fisheye,
                                    std::vector<cv::Mat>& left_out,
                                    std::vector<cv::Mat>& right_out) const {
  const auto check_image = [&](const cv::Mat& im, const char* field, const Fisheye& model) {
    if (im.empty()) throw Error("", field, "a non-empty image", "empty");
    if (im.type() != CV_8UC1)
      throw Error("", field, "an 8-bit single-channel image", "type " + std::to_string(im.type()));
    if (im.cols != model.width() || im.rows != model.height())
      throw Error("", field,
                  std::to_string(model.width()) + "x" + std::to_string(model.height()) +
                      " pixels (the rig's image size)",
                  std::to_string(im.cols) + "x" + std::to_string(im.rows));
  };
  check_image(left_fisheye, "left_image", rig_.left().model);
  check_image(right_fisheye, "right_image", rig_.right().model);
  const std::size_t n = channels_.size();
  left_out.resize(n);
  right_out.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    left_out[k].create(channels_[k].camera.height(), channels_[k].camera.width(), CV_8UC1);
    right_out[k].create(channels_[k].camera.height(), channels_[k].camera.width(), CV_8UC1);
  }
  // 2n independent remaps, each on one thread (small images).
  ThreadPool::shared().parallel_for(0, 2 * n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const std::size_t k = i / 2;
      const bool left = i % 2 == 0;
      rectify_one(left ? left_fisheye : right_fisheye, k, left ? Side::kLeft : Side::kRight,
                  left ? left_out[k] : right_out[k]);
    }
  });
}

Projection MultiChannelRectifier::project(std::size_t channel, Side side,
                                          const Eigen::Vector3d& p_in_camera) const {
  OMNI_CHECK(channel < channels_.size()) << "channel " << channel;
  const RectifiedChannel& ch = channels_[channel];
  const Eigen::Matrix3d& r = side == Side::kLeft ? ch.channel_from_left : ch.channel_from_right;
  return ch.camera.project(r * p_in_camera);
}

}  // namespace omni
