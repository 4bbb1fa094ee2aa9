#pragma once
// A sequence on disk (docs/formats.md): a folder with rig.yaml, frames.csv, left/NNNNNN.png,
// right/NNNNNN.png and, from the simulator, gt/.
//
// frames.csv: header `index,timestamp_ns,x,y,z,qw,qx,qy,qz` then one line a frame; the pose is
// world_from_vehicle (metres, unit quaternion). A sequence without odometry may leave the pose
// out: header `index,timestamp_ns` and two values a line (has_pose false).
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/core/rigid3.hpp"

namespace omni {

struct FrameRecord {
  std::int64_t index = 0;
  std::int64_t timestamp_ns = 0;
  Rigid3 world_from_vehicle;
  bool has_pose = true;  // false: frames.csv gave no pose (world_from_vehicle is the identity)
};

struct StereoImages {
  cv::Mat left, right;  // CV_8U gray
};

// Six-digit image file name of a frame index: 12 -> "000012.png".
std::string frame_file_name(std::int64_t index);

class SequenceReader {
 public:
  // Reads rig.yaml and frames.csv. A bad frames.csv line is reported (bad_lines()) and skipped,
  // the good lines are kept. Throws omni::Error naming the file and line for a missing or
  // non-regular rig.yaml or frames.csv, a frame index given twice, a timestamp smaller than the
  // previous line's, no frame at all, or more than limits::kMaxFrames frames.
  explicit SequenceReader(std::filesystem::path dir);
  // The frames.csv checks on text (csv_name names it in errors), with a given rig; dir() is
  // empty, so load() finds no images.
  SequenceReader(const Rig& rig, const std::string& frames_csv_text, const std::string& csv_name);

  const std::filesystem::path& dir() const { return dir_; }
  const Rig& rig() const { return rig_; }
  const std::vector<FrameRecord>& frames() const { return frames_; }
  // "frames.csv:LINE: what is wrong" for every skipped line.
  const std::vector<std::string>& bad_lines() const { return bad_lines_; }

  // Loads both images of frames()[i] as 8-bit gray. Throws omni::Error naming the file when an
  // image is missing, not a regular file, unreadable or not of the rig's image size (the PNG
  // header is checked before the image is decoded).
  StereoImages load(std::size_t i) const;

 private:
  void parse_frames(LineReader& in, const std::string& csv);

  std::filesystem::path dir_;
  Rig rig_;
  std::vector<FrameRecord> frames_;
  std::vector<std::string> bad_lines_;
};

class SequenceWriter {
 public:
  // Creates dir (and left/, right/). Refuses a non-empty dir unless overwrite is set (then only
  // the files it writes are replaced). Without poses, frames.csv is `index,timestamp_ns` alone
  // (a recording without odometry) and the frames' world_from_vehicle is not written.
  SequenceWriter(std::filesystem::path dir, const Rig& rig, bool overwrite = false,
                 bool with_poses = true);
  ~SequenceWriter();
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  // Writes the images (each atomically, never through a link) and appends the frames.csv line
  // (flushed at once). Throws WriteError naming the file when a write fails.
  void write(const FrameRecord& frame, const StereoImages& images);

 private:
  std::filesystem::path dir_;
  std::FILE* csv_ = nullptr;
  bool with_poses_ = true;
};

}  // namespace omni
