#include "omni/camera/rig_io.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core/eigen.hpp>

#include "omni/camera/field_of_view.hpp"
#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/core/yaml_input.hpp"

namespace omni {
namespace {

constexpr int kFormatVersion = 1;

// An image size read as numbers: whole numbers in [1, limits::kMaxImageSide] (checked before
// the conversion to int, and before any image of that size is allocated).
void check_image_size(const std::vector<double>& size, const std::string& path,
                      const std::string& field) {
  for (double v : size)
    if (!(v >= 1 && v <= limits::kMaxImageSide && v == std::floor(v)))
      throw Error(path, field,
                  "whole numbers of pixels in [1, " + std::to_string(limits::kMaxImageSide) + "]",
                  truncate_for_message(std::to_string(v)));
}

class RigReader {
 public:
  explicit RigReader(std::string path) : path_(std::move(path)) {}

  cv::FileNode need(const cv::FileNode& parent, const std::string& key, const std::string& field,
                    const std::string& expected) const {
    if (!parent.isMap()) throw Error(path_, field, expected + " (in a mapping)", describe(parent));
    cv::FileNode n = parent[key];
    if (n.empty() || n.isNone()) throw Error(path_, field, expected, "nothing (missing)");
    return n;
  }
  double number(const cv::FileNode& parent, const std::string& key, const std::string& prefix) const {
    const cv::FileNode n = need(parent, key, prefix + key, "a number");
    if (!n.isReal() && !n.isInt()) throw Error(path_, prefix + key, "a number", describe(n));
    return double(n);
  }
  std::vector<double> numbers(const cv::FileNode& parent, const std::string& key,
                              const std::string& prefix, std::size_t count) const {
    const std::string expected = "a list of " + std::to_string(count) + " numbers";
    const cv::FileNode n = need(parent, key, prefix + key, expected);
    if (!n.isSeq() || n.size() != count) throw Error(path_, prefix + key, expected, describe(n));
    std::vector<double> v;
    for (const auto& e : n) {
      if (!e.isReal() && !e.isInt()) throw Error(path_, prefix + key, expected, "a non-number");
      v.push_back(double(e));
    }
    return v;
  }
  Eigen::Matrix4d matrix4(const cv::FileNode& parent, const std::string& key,
                          const std::string& prefix) const {
    const std::string expected = "a 4x4 !!opencv-matrix";
    const cv::FileNode n = need(parent, key, prefix + key, expected);
    // OpenCV allocates rows x cols before it compares with the data: check the sizes first.
    if (!n.isMap() || !n["rows"].isInt() || !n["cols"].isInt() || int(n["rows"]) != 4 ||
        int(n["cols"]) != 4 || !n["data"].isSeq() || n["data"].size() != 16)
      throw Error(path_, prefix + key, expected, describe(n));
    cv::Mat m;
    try {
      n >> m;
    } catch (const cv::Exception&) {
      throw Error(path_, prefix + key, expected, describe(n));
    }
    if (m.rows != 4 || m.cols != 4) throw Error(path_, prefix + key, expected, describe(n));
    m.convertTo(m, CV_64F);
    Eigen::Matrix4d e;
    cv::cv2eigen(m, e);
    if (!e.allFinite()) throw Error(path_, prefix + key, "a finite rigid transform", "NaN or infinity");
    if ((e.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9 ||
        (e.topLeftCorner<3, 3>() * e.topLeftCorner<3, 3>().transpose() - Eigen::Matrix3d::Identity())
                .norm() > 1e-6)
      throw Error(path_, prefix + key, "a rigid transform (orthonormal rotation, last row 0 0 0 1)");
    return e;
  }
  static std::string describe(const cv::FileNode& n) {
    if (n.isString()) return quote_for_message(std::string(n));
    if (n.isSeq()) return "a list of " + std::to_string(n.size());
    if (n.isMap()) return "a mapping";
    if (n.isInt() || n.isReal()) return std::to_string(double(n));
    return "an unexpected value";
  }

  RigCamera camera(const cv::FileNode& node, int index) const {
    const std::string p = "cameras[" + std::to_string(index) + "].";
    RigCamera cam;
    const cv::FileNode name = need(node, "name", p + "name", "a string");
    if (!name.isString()) throw Error(path_, p + "name", "a string", describe(name));
    cam.name = std::string(name);
    const cv::FileNode model = need(node, "model", p + "model", "'kannala_brandt'");
    if (!model.isString() || std::string(model) != "kannala_brandt")
      throw Error(path_, p + "model", "'kannala_brandt'", describe(model));
    const auto size = numbers(node, "image_size", p, 2);
    check_image_size(size, path_, p + "image_size");
    const auto d = numbers(node, "distortion", p, 4);
    try {
      cam.model = Fisheye(int(size[0]), int(size[1]), number(node, "fx", p), number(node, "fy", p),
                          number(node, "cx", p), number(node, "cy", p), {d[0], d[1], d[2], d[3]},
                          number(node, "fov_deg", p));
    } catch (const Error& e) {
      if (!e.file().empty()) throw;
      throw Error(path_, p + e.field(), e.expected(), e.got());
    }
    cam.vehicle_from_camera = Rigid3::from_matrix(matrix4(node, "vehicle_from_camera", p));
    try {
      check_rig_camera(cam);
    } catch (const Error& e) {
      throw Error(path_, p + e.field(), e.expected(), e.got());
    }
    return cam;
  }

  Rig read() const {
    const std::string text = read_text_file(path_, "a rig.yaml file", limits::kMaxConfigBytes);
    return parse(text);
  }

  Rig parse(const std::string& text) const {
    // OpenCV's parser throws std::exception-derived errors besides cv::Exception (a fuzzed
    // rig.yaml made it throw std::length_error): any of them is a bad file.
    try {
      return parse_storage(text);
    } catch (const Error&) {
      throw;
    } catch (const cv::Exception& e) {
      throw Error(path_, "", "an OpenCV FileStorage YAML file",
                  "unparsable YAML (" + truncate_for_message(e.err) + ")");
    } catch (const std::exception& e) {
      throw Error(path_, "", "an OpenCV FileStorage YAML file",
                  "unparsable YAML (" + truncate_for_message(e.what()) + ")");
    }
  }

 private:
  Rig parse_storage(const std::string& text) const {
    // OpenCV's parser recurses per nesting level, and loops for ever on some invalid YAML: bound
    // the nesting and vet the syntax (yaml-cpp) before handing it the text.
    check_storage_nesting(text, path_);
    check_yaml_text(text, path_);
    cv::FileStorage fs;
    try {
      fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    } catch (const cv::Exception& e) {
      throw Error(path_, "", "an OpenCV FileStorage YAML file",
                  "unparsable YAML (" + truncate_for_message(e.err) + ")");
    }
    if (!fs.isOpened()) throw Error(path_, "", "an OpenCV FileStorage YAML file", "unreadable");
    const cv::FileNode root = fs.root();
    const double version = number(root, "format_version", "");
    if (version != kFormatVersion)
      throw Error(path_, "format_version", std::to_string(kFormatVersion), describe(root["format_version"]));
    const cv::FileNode cams = need(root, "cameras", "cameras", "a list of 2 cameras");
    if (!cams.isSeq() || cams.size() != 2)
      throw Error(path_, "cameras", "a list of 2 cameras (left, right)", describe(cams));
    EgoBody body;
    const cv::FileNode b = root["ego_body"];
    if (!b.empty() && !b.isNone()) {
      const auto c = numbers(b, "center", "ego_body.", 3), s = numbers(b, "size", "ego_body.", 3);
      body.center = {c[0], c[1], c[2]};
      body.size = {s[0], s[1], s[2]};
    } else {
      body.size.setZero();
    }
    Rig rig(camera(cams[0], 0), camera(cams[1], 1), body);
    try {
      check_rig(rig);
    } catch (const Error& e) {
      throw Error(path_, e.field(), e.expected(), e.got());
    }
    return rig;
  }

  std::string path_;
};

}  // namespace

Rig read_rig(const std::string& path) { return RigReader(path).read(); }

Rig parse_rig(const std::string& text, const std::string& path) { return RigReader(path).parse(text); }

void write_rig(const Rig& rig, const std::string& path) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!fs.isOpened()) throw Error(path, "", "a writable path");
  fs << "format_version" << kFormatVersion;
  fs.writeComment("omnistereo rig: Kannala-Brandt (OpenCV fisheye) cameras; "
                  "vehicle frame x forward, y left, z up, metres");
  fs << "cameras" << "[";
  for (const RigCamera* cam : {&rig.left(), &rig.right()}) {
    const Fisheye& m = cam->model;
    cv::Mat t;
    cv::eigen2cv(cam->vehicle_from_camera.matrix(), t);
    fs << "{" << "name" << cam->name << "model" << "kannala_brandt";
    fs << "image_size" << "[:" << m.width() << m.height() << "]";
    fs << "fx" << m.fx() << "fy" << m.fy() << "cx" << m.cx() << "cy" << m.cy();
    fs << "distortion" << "[:" << m.k()[0] << m.k()[1] << m.k()[2] << m.k()[3] << "]";
    fs << "fov_deg" << m.fov_deg() << "vehicle_from_camera" << t << "}";
  }
  fs << "]";
  const EgoBody& b = rig.body();
  fs << "ego_body" << "{" << "center" << "[:" << b.center.x() << b.center.y() << b.center.z() << "]"
     << "size" << "[:" << b.size.x() << b.size.y() << b.size.z() << "]" << "}";
}

void write_kalibr_camchain(const Rig& rig, const std::string& path) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  const auto row = [&](const auto& values) {
    e << YAML::Flow << YAML::BeginSeq;
    for (double v : values) e << v;
    e << YAML::EndSeq;
  };
  e << YAML::BeginMap;
  const Rigid3 right_from_left = rig.right_from_left();
  for (int i = 0; i < 2; ++i) {
    const Fisheye& m = (i == 0 ? rig.left() : rig.right()).model;
    e << YAML::Key << (i == 0 ? "cam0" : "cam1") << YAML::Value << YAML::BeginMap;
    if (i == 1) {
      e << YAML::Key << "T_cn_cnm1" << YAML::Value << YAML::BeginSeq;
      const Eigen::Matrix4d t = right_from_left.matrix();
      for (int r = 0; r < 4; ++r) row(std::array<double, 4>{t(r, 0), t(r, 1), t(r, 2), t(r, 3)});
      e << YAML::EndSeq;
    }
    e << YAML::Key << "camera_model" << YAML::Value << "pinhole";
    e << YAML::Key << "intrinsics" << YAML::Value;
    row(std::array<double, 4>{m.fx(), m.fy(), m.cx(), m.cy()});
    e << YAML::Key << "distortion_model" << YAML::Value << "equidistant";
    e << YAML::Key << "distortion_coeffs" << YAML::Value;
    row(m.k());
    e << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginSeq << m.width()
      << m.height() << YAML::EndSeq;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  std::ofstream out(path);
  if (!(out << e.c_str() << "\n")) throw Error(path, "", "a writable path");
}

Rig import_kalibr_camchain(const std::string& path, const Rigid3& vehicle_from_left, double fov_deg,
                           const EgoBody& body, std::vector<std::string>* choices,
                           const std::array<ImageCircle, 2>& circles) {
  return parse_kalibr_camchain(
      read_text_file(path, "a Kalibr camchain.yaml", limits::kMaxConfigBytes), path,
      vehicle_from_left, fov_deg, body, choices, circles);
}

Rig parse_kalibr_camchain(const std::string& text, const std::string& path,
                          const Rigid3& vehicle_from_left, double fov_deg, const EgoBody& body,
                          std::vector<std::string>* choices,
                          const std::array<ImageCircle, 2>& circles) {
  const YAML::Node root = parse_yaml(text, path);
  if (!root.IsMap()) throw Error(path, "", "a Kalibr camchain.yaml (a mapping cam0, cam1)");
  auto seq = [&](const YAML::Node& n, const std::string& field, std::size_t count) {
    const std::string expected = "a list of " + std::to_string(count) + " numbers";
    if (!n || !n.IsSequence() || n.size() != count) throw Error(path, field, expected);
    std::vector<double> v;
    try {
      for (const auto& e : n) v.push_back(e.as<double>());
    } catch (const YAML::Exception&) {
      throw Error(path, field, expected);
    }
    return v;
  };
  auto camera = [&](const std::string& key) {
    const YAML::Node c = root[key];
    if (!c || !c.IsMap()) throw Error(path, key, "a camera mapping");
    auto text_of = [&](const char* k) {
      const YAML::Node n = c[k];
      return n && n.IsScalar() ? n.Scalar() : std::string();
    };
    const std::string model = text_of("camera_model");
    if (model != "pinhole")
      throw Error(path, key + ".camera_model", "'pinhole'", quote_for_message(model));
    const std::string dist = text_of("distortion_model");
    if (dist != "equidistant")
      throw Error(path, key + ".distortion_model", "'equidistant' (Kannala-Brandt)",
                  quote_for_message(dist));
    const auto in = seq(c["intrinsics"], key + ".intrinsics", 4);
    const auto d = seq(c["distortion_coeffs"], key + ".distortion_coeffs", 4);
    const auto res = seq(c["resolution"], key + ".resolution", 2);
    check_image_size(res, path, key + ".resolution");
    double fov = fov_deg;
    const bool finite = std::all_of(in.begin(), in.end(), [](double v) { return std::isfinite(v); }) &&
                        std::all_of(d.begin(), d.end(), [](double v) { return std::isfinite(v); });
    if (fov <= 0 && finite) {
      // Kalibr records no field of view: what the image circle (or the frame) and the polynomial allow.
      const FieldOfViewChoice choice = choose_field_of_view(
          in[0], in[1], in[2], in[3], {d[0], d[1], d[2], d[3]}, cv::Size(int(res[0]), int(res[1])),
          circles[key == "cam0" ? 0 : 1]);
      fov = choice.fov_deg;
      if (choices) choices->push_back(key + ": " + choice.explain());
    } else if (fov <= 0) {
      fov = 180;  // the intrinsics' own check below names what is wrong
    }
    try {
      return Fisheye(int(res[0]), int(res[1]), in[0], in[1], in[2], in[3], {d[0], d[1], d[2], d[3]},
                     fov);
    } catch (const Error& e) {
      throw Error(path, key + "." + e.field(), e.expected(), e.got());
    }
  };
  // Kalibr's field names for the ones check_rig_camera names as in rig.yaml.
  auto kalibr_field = [](const std::string& f) {
    if (f == "image_size") return std::string("resolution");
    if (f == "fx" || f == "fy" || f == "cx" || f == "cy") return "intrinsics (" + f + ")";
    if (f == "distortion") return std::string("distortion_coeffs");
    return f;
  };
  const Fisheye left = camera("cam0"), right = camera("cam1");
  const YAML::Node t = root["cam1"]["T_cn_cnm1"];
  if (!t || !t.IsSequence() || t.size() != 4)
    throw Error(path, "cam1.T_cn_cnm1", "a 4x4 matrix (list of 4 rows)");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    const auto row = seq(t[r], "cam1.T_cn_cnm1[" + std::to_string(r) + "]", 4);
    for (int c = 0; c < 4; ++c) m(r, c) = row[c];
  }
  if (!m.allFinite() || (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9 ||
      (m.topLeftCorner<3, 3>() * m.topLeftCorner<3, 3>().transpose() - Eigen::Matrix3d::Identity())
              .norm() > 1e-6)
    throw Error(path, "cam1.T_cn_cnm1",
                "a rigid transform (orthonormal rotation, last row 0 0 0 1)");
  const Rigid3 right_from_left = Rigid3::from_matrix(m);
  Rig rig({"left", left, vehicle_from_left},
          {"right", right, vehicle_from_left * right_from_left.inverse()}, body);
  try {
    check_rig(rig);
  } catch (const Error& e) {
    std::string f = e.field();
    if (f.rfind("cameras[0].", 0) == 0) f = "cam0." + kalibr_field(f.substr(11));
    else if (f.rfind("cameras[1].", 0) == 0) f = "cam1." + kalibr_field(f.substr(11));
    throw Error(path, f, e.expected(), e.got());
  }
  return rig;
}

}  // namespace omni
