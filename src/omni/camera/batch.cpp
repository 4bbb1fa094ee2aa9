#include "omni/camera/batch.hpp"

#include "omni/core/thread_pool.hpp"

namespace omni {

RayImage unproject_image(const Fisheye& camera) {
  RayImage out{cv::Mat::zeros(camera.height(), camera.width(), CV_32FC3),
               cv::Mat::zeros(camera.height(), camera.width(), CV_8U)};
  ThreadPool::shared().parallel_for(0, camera.height(), [&](std::size_t y0, std::size_t y1) {
    for (int y = int(y0); y < int(y1); ++y) {
      auto* ray = out.rays.ptr<cv::Vec3f>(y);
      auto* ok = out.valid.ptr<unsigned char>(y);
      for (int x = 0; x < camera.width(); ++x) {
        const Unprojection u = camera.unproject({double(x), double(y)});
        if (!u.valid) continue;
        ray[x] = cv::Vec3f(float(u.ray.x()), float(u.ray.y()), float(u.ray.z()));
        ok[x] = 255;
      }
    }
  });
  return out;
}

void project_points(const Fisheye& camera, const std::vector<Eigen::Vector3d>& points,
                    std::vector<Eigen::Vector2d>& pixels, std::vector<unsigned char>& valid) {
  pixels.resize(points.size());
  valid.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Projection p = camera.project(points[i]);
    pixels[i] = p.pixel;
    valid[i] = p.valid ? 1 : 0;
  }
}

}  // namespace omni
