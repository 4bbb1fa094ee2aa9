#pragma once
// Result files of `omnistereo run` (docs/formats.md, section Results): obstacles.jsonl (one JSON
// line a frame: the fused obstacles and each detector's pre-fusion hypotheses), scan.jsonl (the
// virtual 360-degree laser scan) and timing.json.
//
// Writers append one line a frame and flush it at once, so a crash never loses the lines of the
// frames before it. Readers name file:line and the field in every error.
#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "omni/detect/obstacle.hpp"
#include "omni/io/output_file.hpp"

namespace omni {

// One line of obstacles.jsonl.
struct ResultFrame {
  std::int64_t frame = 0;
  std::int64_t timestamp_ns = 0;
  std::vector<Obstacle> obstacles;  // the fused (final) output
  // Pre-fusion hypotheses per detector: "dem", "window", ...
  std::map<std::string, std::vector<Obstacle>> hypotheses;
};

// One line of scan.jsonl. ranges[i] is the distance (m) to the nearest obstacle at bearing
// i * bearing_step_deg, counter-clockwise from +x, measured from origin (vehicle frame); +inf
// where the area of interest is free along that bearing, NaN where it is unknown.
struct ScanFrame {
  std::int64_t frame = 0;
  std::int64_t timestamp_ns = 0;
  double bearing_step_deg = 1.0;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // m, vehicle frame
  std::vector<float> ranges;
  // m, per bearing: how far the floor is known free (VirtualScan::free_m); empty in files
  // written before it existed.
  std::vector<float> free_m;
};

// timing.json: per pipeline stage, milliseconds over the frames of a run.
struct StageTiming {
  double median_ms = 0, p95_ms = 0, max_ms = 0;
};
struct RunTiming {
  std::int64_t frames = 0;
  double fps = 0;                             // whole-pipeline frames per second
  std::map<std::string, StageTiming> stages;  // stage name -> statistics
};

// JSON conversions. The *_from_json functions throw omni::Error naming `where` (file:line) and
// the field (`field` prefixes it, e.g. "obstacles[3]").
nlohmann::json to_json(const Obstacle& o);
Obstacle obstacle_from_json(const nlohmann::json& j, const std::string& where,
                            const std::string& field, const std::string& default_source = "dem");
nlohmann::json to_json(const ResultFrame& f);
ResultFrame result_frame_from_json(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const ScanFrame& s);
ScanFrame scan_frame_from_json(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const RunTiming& t);
RunTiming run_timing_from_json(const nlohmann::json& j, const std::string& where);

// Appends one JSON line a call to a file, each line with one write() so that a crash or a kill
// leaves whole lines only. Never writes through a symlink (output_file.hpp: open_output_fd).
class JsonlWriter {
 public:
  // Truncates an existing file unless append is set (a symlink at path is then replaced by the
  // file; with append it is an error). Throws WriteError naming the file when it cannot be opened.
  explicit JsonlWriter(std::filesystem::path path, bool append = false);
  ~JsonlWriter();
  JsonlWriter(const JsonlWriter&) = delete;
  JsonlWriter& operator=(const JsonlWriter&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // Writes dump_json(j) and a newline. Throws WriteError naming the file when the write fails
  // (disk full, file size limit): the part of the line written is cut off again, so the file ends
  // with its last whole line, and every later write throws too (never a gap followed by lines).
  void write(const nlohmann::json& j);
  // Lines written by this writer.
  std::int64_t lines() const { return lines_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::int64_t size_ = 0;  // bytes of whole lines in the file
  std::int64_t lines_ = 0;
  bool failed_ = false;
};

class ObstaclesWriter {
 public:
  explicit ObstaclesWriter(std::filesystem::path path, bool append = false)
      : out_(std::move(path), append) {}
  void write(const ResultFrame& f) { out_.write(to_json(f)); }
  const std::filesystem::path& path() const { return out_.path(); }

 private:
  JsonlWriter out_;
};

class ScanWriter {
 public:
  explicit ScanWriter(std::filesystem::path path, bool append = false)
      : out_(std::move(path), append) {}
  void write(const ScanFrame& s) { out_.write(to_json(s)); }
  const std::filesystem::path& path() const { return out_.path(); }

 private:
  JsonlWriter out_;
};

// Reads a whole obstacles.jsonl / scan.jsonl. A missing file throws omni::Error naming it. A
// malformed line throws omni::Error naming file:line and the field, unless bad_lines is given:
// then the line is skipped and "file:line: what is wrong" appended to *bad_lines (a crash can
// leave the last line cut short; the good lines still count).
std::vector<ResultFrame> read_obstacles(const std::string& path,
                                        std::vector<std::string>* bad_lines = nullptr);
std::vector<ScanFrame> read_scan(const std::string& path,
                                 std::vector<std::string>* bad_lines = nullptr);

// timing.json, pretty-printed, written atomically (write_json_atomic; a failure is a WriteError).
// Read errors name the file and the field.
void write_timing(const std::string& path, const RunTiming& t);
RunTiming read_timing(const std::string& path);

}  // namespace omni
