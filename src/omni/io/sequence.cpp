#include "omni/io/sequence.hpp"

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"

namespace omni {

namespace fs = std::filesystem;

std::string frame_file_name(std::int64_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld.png", static_cast<long long>(index));
  return buf;
}

namespace {
constexpr const char* kCsvHeader = "index,timestamp_ns,x,y,z,qw,qx,qy,qz";
constexpr const char* kCsvHeaderNoPose = "index,timestamp_ns";

// Parses one frames.csv line; returns an empty string on success, else what is wrong.
std::string parse_frame_line(const std::string& line, bool with_pose, FrameRecord& out) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  const std::size_t want = with_pose ? 9 : 2;
  if (cells.size() != want)
    return "expected " + std::to_string(want) + " comma-separated values, got " +
           std::to_string(cells.size());
  out.has_pose = with_pose;
  try {
    std::size_t used = 0;
    out.index = std::stoll(cells[0], &used);
    if (used != cells[0].size() || out.index < 0) return "index: expected a non-negative integer";
    out.timestamp_ns = std::stoll(cells[1], &used);
    if (used != cells[1].size()) return "timestamp_ns: expected an integer";
    if (!with_pose) return "";
    double v[7];
    for (int i = 0; i < 7; ++i) {
      v[i] = std::stod(cells[2 + i], &used);
      if (used != cells[2 + i].size() || !std::isfinite(v[i])) return "pose: expected numbers";
    }
    Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) return "qw,qx,qy,qz: expected a unit quaternion";
    out.world_from_vehicle = Rigid3(q, Eigen::Vector3d(v[0], v[1], v[2]));
  } catch (const std::exception&) {
    return "expected numbers";
  }
  return "";
}
}  // namespace

SequenceReader::SequenceReader(fs::path dir) : dir_(std::move(dir)) {
  if (!fs::is_directory(dir_)) throw Error(dir_.string(), "", "a sequence folder", "no such folder");
  rig_ = read_rig((dir_ / "rig.yaml").string());
  const fs::path csv = dir_ / "frames.csv";
  std::ifstream in(csv);
  if (!in) throw Error(csv.string(), "", "a frames.csv file", "no such file");
  std::string line;
  int lineno = 0;
  bool with_pose = true;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (lineno == 1 && line.rfind("index", 0) == 0) {
      with_pose = line != kCsvHeaderNoPose;
      if (line != kCsvHeader && with_pose)
        throw Error(csv.string() + ":1", "header",
                    std::string("'") + kCsvHeader + "' (or '" + kCsvHeaderNoPose + "')",
                    "'" + line + "'");
      continue;
    }
    FrameRecord f;
    const std::string err = parse_frame_line(line, with_pose, f);
    if (!err.empty()) {
      bad_lines_.push_back("frames.csv:" + std::to_string(lineno) + ": " + err);
      continue;
    }
    frames_.push_back(f);
  }
}

StereoImages SequenceReader::load(std::size_t i) const {
  const FrameRecord& f = frames_.at(i);
  StereoImages out;
  for (Side side : {Side::kLeft, Side::kRight}) {
    const fs::path p = dir_ / (side == Side::kLeft ? "left" : "right") / frame_file_name(f.index);
    if (!fs::is_regular_file(p)) throw Error(p.string(), "", "an image file", "no such file");
    cv::Mat img = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw Error(p.string(), "", "a readable PNG image", "unreadable or corrupt");
    const Fisheye& m = rig_.camera(side).model;
    if (img.cols != m.width() || img.rows != m.height())
      throw Error(p.string(), "image size",
                  std::to_string(m.width()) + "x" + std::to_string(m.height()) + " as in rig.yaml",
                  std::to_string(img.cols) + "x" + std::to_string(img.rows));
    (side == Side::kLeft ? out.left : out.right) = img;
  }
  return out;
}

SequenceWriter::SequenceWriter(fs::path dir, const Rig& rig, bool overwrite) : dir_(std::move(dir)) {
  if (fs::exists(dir_) && !fs::is_empty(dir_) && !overwrite)
    throw Error(dir_.string(), "", "an empty or new folder (use --force to overwrite)",
                "a non-empty folder");
  fs::create_directories(dir_ / "left");
  fs::create_directories(dir_ / "right");
  write_rig(rig, (dir_ / "rig.yaml").string());
  csv_ = std::fopen((dir_ / "frames.csv").c_str(), "w");
  if (!csv_) throw Error((dir_ / "frames.csv").string(), "", "a writable file");
  std::fprintf(csv_, "%s\n", kCsvHeader);
}

SequenceWriter::~SequenceWriter() {
  if (csv_) std::fclose(csv_);
}

void SequenceWriter::write(const FrameRecord& f, const StereoImages& images) {
  const std::string name = frame_file_name(f.index);
  for (const auto& [sub, img] : {std::pair{"left", &images.left}, std::pair{"right", &images.right}}) {
    const fs::path p = dir_ / sub / name;
    if (!cv::imwrite(p.string(), *img)) throw Error(p.string(), "", "a writable image path");
  }
  const Eigen::Quaterniond q = f.world_from_vehicle.quaternion();
  const Eigen::Vector3d& t = f.world_from_vehicle.translation();
  std::fprintf(csv_, "%lld,%lld,%.9g,%.9g,%.9g,%.12g,%.12g,%.12g,%.12g\n",
               static_cast<long long>(f.index), static_cast<long long>(f.timestamp_ns), t.x(), t.y(),
               t.z(), q.w(), q.x(), q.y(), q.z());
  std::fflush(csv_);
}

}  // namespace omni
