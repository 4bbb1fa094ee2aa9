#include "omni/io/sequence.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <unordered_map>

#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/io/output_file.hpp"
#include "omni/io/png_header.hpp"

namespace omni {

namespace fs = std::filesystem;

std::string frame_file_name(std::int64_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld.png", static_cast<long long>(index));
  return buf;
}

namespace {
// A frames.csv line holds 9 numbers: 4 KiB is plenty.
constexpr std::size_t kMaxCsvLineBytes = 4096;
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
  std::error_code ec;
  if (!fs::is_directory(dir_, ec))
    throw Error(dir_.string(), "", "a sequence folder", describe_path(dir_));
  rig_ = read_rig((dir_ / "rig.yaml").string());
  const fs::path csv = dir_ / "frames.csv";
  LineReader in(csv, "a frames.csv file", limits::kMaxTableBytes, kMaxCsvLineBytes);
  parse_frames(in, csv.string());
}

SequenceReader::SequenceReader(const Rig& rig, const std::string& frames_csv_text,
                               const std::string& csv_name)
    : rig_(rig) {
  LineReader in(LineReader::InMemory{frames_csv_text}, csv_name, kMaxCsvLineBytes);
  parse_frames(in, csv_name);
}

void SequenceReader::parse_frames(LineReader& in, const std::string& csv) {
  std::string line;
  // Where each index was first seen, for the duplicate error.
  std::unordered_map<std::int64_t, int> line_of_index;
  int previous_line = 0;
  bool with_pose = true;
  while (in.next(line)) {
    const int lineno = in.line_number();
    if (line.empty()) continue;
    if (lineno == 1 && line.rfind("index", 0) == 0) {
      with_pose = line != kCsvHeaderNoPose;
      if (line != kCsvHeader && with_pose)
        throw Error(csv + ":1", "header",
                    std::string("'") + kCsvHeader + "' (or '" + kCsvHeaderNoPose + "')",
                    quote_for_message(line));
      continue;
    }
    FrameRecord f;
    const std::string err = parse_frame_line(line, with_pose, f);
    if (!err.empty()) {
      bad_lines_.push_back("frames.csv:" + std::to_string(lineno) + ": " + err);
      continue;
    }
    const std::string where = csv + ":" + std::to_string(lineno);
    if (std::int64_t(frames_.size()) >= limits::kMaxFrames)
      throw Error(where, "", "at most " + std::to_string(limits::kMaxFrames) + " frames", "more");
    const auto [it, fresh] = line_of_index.emplace(f.index, lineno);
    if (!fresh)
      throw Error(where, "index", "each frame index once",
                  std::to_string(f.index) + " again (first on line " + std::to_string(it->second) +
                      ")");
    // The tracker steps by the time between frames: time must not run backwards.
    if (!frames_.empty() && f.timestamp_ns < frames_.back().timestamp_ns)
      throw Error(where, "timestamp_ns",
                  "timestamps that do not decrease (line " + std::to_string(previous_line) +
                      " has " + std::to_string(frames_.back().timestamp_ns) + ")",
                  std::to_string(f.timestamp_ns));
    frames_.push_back(f);
    previous_line = lineno;
  }
  if (frames_.empty())
    throw Error(csv, "", "at least one frame line after the header",
                bad_lines_.empty() ? "none" : bad_lines_.front());
}

StereoImages SequenceReader::load(std::size_t i) const {
  const FrameRecord& f = frames_.at(i);
  StereoImages out;
  for (Side side : {Side::kLeft, Side::kRight}) {
    const fs::path p = dir_ / (side == Side::kLeft ? "left" : "right") / frame_file_name(f.index);
    check_readable_file(p, "a PNG image", limits::kMaxImageBytes);
    const Fisheye& m = rig_.camera(side).model;
    // The header first: a PNG claiming a huge size is refused before it is decoded.
    check_png_size(p, m.width(), m.height(), "as in rig.yaml");
    cv::Mat img;
    try {
      img = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception& e) {
      throw Error(p.string(), "", "a readable PNG image", truncate_for_message(e.err));
    }
    if (img.empty()) throw Error(p.string(), "", "a readable PNG image", "unreadable or corrupt");
    if (img.cols != m.width() || img.rows != m.height())
      throw Error(p.string(), "image size",
                  std::to_string(m.width()) + "x" + std::to_string(m.height()) + " as in rig.yaml",
                  std::to_string(img.cols) + "x" + std::to_string(img.rows));
    (side == Side::kLeft ? out.left : out.right) = img;
  }
  return out;
}

SequenceWriter::SequenceWriter(fs::path dir, const Rig& rig, bool overwrite, bool with_poses)
    : dir_(std::move(dir)), with_poses_(with_poses) {
  if (fs::exists(dir_) && !fs::is_empty(dir_) && !overwrite)
    throw Error(dir_.string(), "", "an empty or new folder (use --force to overwrite)",
                "a non-empty folder");
  make_output_subdir(dir_ / "left");
  make_output_subdir(dir_ / "right");
  remove_symlink(dir_ / "rig.yaml");  // write_rig follows links
  write_rig(rig, (dir_ / "rig.yaml").string());
  csv_ = ::fdopen(open_output_fd(dir_ / "frames.csv", false), "w");
  if (!csv_) throw WriteError((dir_ / "frames.csv").string(), "", "a writable file", std::strerror(errno));
  std::fprintf(csv_, "%s\n", with_poses_ ? kCsvHeader : kCsvHeaderNoPose);
}

SequenceWriter::~SequenceWriter() {
  if (csv_) std::fclose(csv_);
}

void SequenceWriter::write(const FrameRecord& f, const StereoImages& images) {
  const std::string name = frame_file_name(f.index);
  for (const auto& [sub, img] : {std::pair{"left", &images.left}, std::pair{"right", &images.right}}) {
    const fs::path p = dir_ / sub / name;
    write_image_atomic(p, *img);
  }
  const Eigen::Quaterniond q = f.world_from_vehicle.quaternion();
  const Eigen::Vector3d& t = f.world_from_vehicle.translation();
  const int written =
      with_poses_ ? std::fprintf(csv_, "%lld,%lld,%.9g,%.9g,%.9g,%.12g,%.12g,%.12g,%.12g\n",
                                 static_cast<long long>(f.index), static_cast<long long>(f.timestamp_ns),
                                 t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z())
                  : std::fprintf(csv_, "%lld,%lld\n", static_cast<long long>(f.index),
                                 static_cast<long long>(f.timestamp_ns));
  if (written < 0 || std::fflush(csv_) != 0)
    throw WriteError((dir_ / "frames.csv").string(), "", "room to write a line", std::strerror(errno));
}

}  // namespace omni
