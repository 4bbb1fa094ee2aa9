#pragma once
// The fisheye ray caster. Every pixel's ray is the camera layer's unproject() of its centre, so the
// images follow exactly the model the pipeline uses. Per pixel: closest hit in the BVH (floor and
// ceiling analytically), procedural albedo, light from the nearest ceiling lamps with a shadow ray
// to the brightest, supersampling on edges; then the sensor: exposure, vignetting, blur, noise.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/sim/world.hpp"

namespace omni::sim {

// Where a camera's render spent its time (wall seconds), for `omnistereo bench simulate`.
struct RenderStats {
  double bin_s = 0, primary_s = 0, antialias_s = 0, sensor_s = 0;
  std::int64_t edge_pixels = 0;  // pixels that got the extra anti-aliasing samples
};

struct CameraFrame {
  RenderStats stats;
  cv::Mat radiance;  // CV_32FC3, linear light
  cv::Mat depth;  // CV_32F, metres along the ray (= distance from the optical centre); 0 = no hit
  cv::Mat instance;  // CV_16U, object ids (world.hpp)
  cv::Mat surface;   // CV_32S (read as uint32), TraceResult::surface of each pixel's centre ray
  cv::Mat image;     // CV_8U (or CV_8UC3 with sensor.color), what the camera writes
};

// Primary rays all start at the camera, so the primitives can be binned by where they project:
// each 16 x 16 pixel tile lists the primitives whose projection may cover it and that its ray
// cone may meet, nearest first, and a pixel tests them in that order until the next is farther
// than its hit. Built per frame and
// camera; tiles with long lists, and primitives that are too big or reach behind the lens, fall
// back to the BVH.
struct CameraBins {
  int tile = 16, nx = 0, ny = 0;
  // nx * ny + 1 offsets into prim / near: the projection's candidates; those the cone keeps
  // come first, sorted.
  std::vector<std::uint32_t> start;
  std::vector<std::uint32_t> prim;    // indices into the scene's prims
  std::vector<float> near;            // distance from the camera to the primitive's bounds
  std::vector<std::uint8_t> use_bvh;  // per tile
  // Too big to bin by projection: listed in every tile whose ray cone may meet them.
  std::vector<std::uint32_t> always;
  // The lists again in blocks of four with the primitives' bounds (grown by a millimetre, relative
  // to the camera's eye: every ray that reads the lists starts there), for a four-wide box test
  // before the exact one; a block's unused lanes have near = +inf.
  struct Block {
    float lo_x[4], lo_y[4], lo_z[4], hi_x[4], hi_y[4], hi_z[4], near[4];
    std::uint32_t prim[4];
    // Axis-aligned boxes (most exact tests): the exact test's slab offsets from the eye
    // (hit_box_slabs), worked out once; lanes whose bit in `aligned` is clear use intersect().
    float box_lo_x[4], box_lo_y[4], box_lo_z[4], box_hi_x[4], box_hi_y[4], box_hi_z[4];
    std::uint32_t aligned;
  };
  std::vector<std::uint32_t> block_start;  // nx * ny + 1 offsets into blocks
  std::vector<Block> blocks;
};

// One tile's list as the tracer reads it, looked up once for a run of pixels in the same tile.
struct TileList {
  const CameraBins::Block* begin = nullptr;
  const CameraBins::Block* end = nullptr;
  bool use_bvh = true;  // a long list: the BVH instead
};

// The cone that holds every ray of a tile (camera frame), for culling the primitives of its list.
struct TileCone {
  V3 axis{0, 0, 1};
  float sin_half = 2;  // > 1: no valid pixel, or too wide to cull with
};

struct TraceResult {
  V3 radiance;
  float t = 0;  // distance along the unit ray, 0 = nothing hit
  std::uint16_t instance = 0;
  // What was hit: 0 nothing, 1 floor, 2 ceiling, else 8 (primitive index + 1) + face (0..5).
  std::uint32_t surface = 0;
};

class Renderer {
 public:
  Renderer(const World& world, const Rig& rig);

  // Renders one camera of the scene; t: scene time (s) for exposure changes; noise_seed: the
  // frame's sensor noise.
  void render(const Scene& scene, Side side, double t, std::uint64_t noise_seed,
              CameraFrame& out) const;

  // One ray in the world frame (dir unit); footprint_rad: the pixel's angular size. With bins,
  // the primary hit comes from pixel (px, py)'s tile list instead of the BVH (origin: the eye of
  // the camera the bins were made for).
  TraceResult trace(const Scene& scene, V3 origin, V3 dir, float footprint_rad,
                    const CameraBins* bins = nullptr, int px = 0, int py = 0) const;

  // Bins for one camera at the scene's pose (see CameraBins); use_tiles = false renders with the
  // BVH alone (the reference the tests compare with).
  void bin(const Scene& scene, Side side, CameraBins& out) const;
  void set_use_tiles(bool on) { use_tiles_ = on; }

  // Pixels an object covers when nothing else is in the scene (`alone`: a tree of its
  // primitives only), counted every `stride` pixels inside rect and scaled back by stride^2.
  double unoccluded_pixels(const Scene& scene, Side side, const Bvh& alone, const cv::Rect& rect,
                           int stride) const;

  // Unit rays of a camera (CV_32FC3, camera frame) and its field-of-view mask.
  const cv::Mat& rays(Side side) const { return rays_[int(side)]; }
  const cv::Mat& valid(Side side) const { return valid_[int(side)]; }

 private:
  // The same with the pixel's tile list (nullptr: the BVH); a hit on same_surface (when not 0)
  // returns same_radiance without shading it.
  // The vectors by reference: by value, their packed registers went through the stack.
  TraceResult trace(const Scene& scene, const V3& origin, const V3& dir, float footprint_rad,
                    const TileList* tile, std::uint32_t same_surface,
                    const V3& same_radiance) const;
  // Its body, inlined into the primary rays' loop (saves the call's register traffic there; in
  // the anti-aliasing loop, with a tenth of the rays, inlining measured worse).
  TraceResult trace_inline(const Scene& scene, const V3& origin, const V3& dir, float footprint_rad,
                           const TileList* tile, std::uint32_t same_surface,
                           const V3& same_radiance) const;
  // render()'s passes over rows [y0, y1) (the camera at to_world and eye; lists: the bins or
  // nullptr); antialias_rows returns its edge pixels.
  void primary_rows(const Scene& scene, Side side, M3 to_world, V3 eye, const CameraBins* lists,
                    int y0, int y1, CameraFrame& out) const;
  std::int64_t antialias_rows(const Scene& scene, Side side, M3 to_world, V3 eye,
                              const CameraBins* lists, int y0, int y1, CameraFrame& out) const;
  // baked_shadow: the static shadow when known, else -1 (a ray against everything).
  V3 shade(const Scene& scene, V3 p, V3 n, V3 albedo, float baked_shadow) const;

  struct ToneEntry {
    float v, sigma;  // gray level and noise sigma, gray levels
  };
  static constexpr int kToneSteps = 1024;

  const World& world_;
  Rig rig_;
  float ambient_, intensity_;  // the scenario's lighting, read once per shaded point
  bool shadows_;
  std::vector<ToneEntry> tone_;  // kToneSteps + 1 entries on sqrt(linear light)
  cv::Mat rays_[2], valid_[2], vignette_[2];
  std::vector<TileCone> cones_[2];  // per 16 x 16 tile, row-major
  float pixel_angle_[2] = {0.003f, 0.003f};
  bool use_tiles_ = true;
};

}  // namespace omni::sim
