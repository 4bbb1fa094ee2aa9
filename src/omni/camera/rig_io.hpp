#pragma once
// rig.yaml (OpenCV FileStorage YAML, so cv::FileStorage reads it too) and Kalibr camchain import.
// The format is documented in docs/formats.md.
#include <array>
#include <string>
#include <vector>

#include "omni/camera/image_circle.hpp"
#include "omni/camera/rig.hpp"

namespace omni {

// Throws omni::Error naming the file and the field (e.g. "cameras[1].fx") on any problem.
// The file must be a regular file of at most limits::kMaxConfigBytes, nested at most
// limits::kMaxNestingDepth levels; every field is checked with check_rig.
Rig read_rig(const std::string& path);
// read_rig on text already read; path names it in errors.
Rig parse_rig(const std::string& text, const std::string& path);
void write_rig(const Rig& rig, const std::string& path);

// Kalibr camchain.yaml with two cameras (cam0 = left, cam1 = right), camera_model pinhole and
// distortion_model equidistant (= Kannala-Brandt). Kalibr gives only the cameras' relative pose,
// so the left camera keeps vehicle_from_left; the right follows from T_cn_cnm1. Kalibr records no
// field of view either. fov_deg > 0 sets it; fov_deg 0: each camera's is the largest ray angle
// its image circle reaches (circles[0] for cam0, circles[1] for cam1, found from the cameras'
// images by ImageCircleFinder) or, for a circle not found, its frame's corners, capped where the
// distortion polynomial turns (choose_field_of_view); each choice is appended to *choices.
Rig import_kalibr_camchain(const std::string& path, const Rigid3& vehicle_from_left,
                           double fov_deg = 0, const EgoBody& body = {},
                           std::vector<std::string>* choices = nullptr,
                           const std::array<ImageCircle, 2>& circles = {});
// The rig's cameras as a Kalibr camchain.yaml (what import_kalibr_camchain reads; the mounting,
// the field of view and the ego body, which Kalibr does not record, are left out).
void write_kalibr_camchain(const Rig& rig, const std::string& path);
// import_kalibr_camchain on text already read; path names it in errors.
Rig parse_kalibr_camchain(const std::string& text, const std::string& path,
                          const Rigid3& vehicle_from_left, double fov_deg = 0,
                          const EgoBody& body = {}, std::vector<std::string>* choices = nullptr,
                          const std::array<ImageCircle, 2>& circles = {});

}  // namespace omni
