#include "omni/io/results.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <unistd.h>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/io/json_input.hpp"
#include "omni/io/ground_truth.hpp"

namespace omni {

using nlohmann::json;

namespace {

const json& need(const json& j, const char* key, const std::string& where, const std::string& field,
                 const std::string& expected) {
  if (!j.is_object() || !j.contains(key))
    throw Error(where, field + key, expected, "nothing (missing)");
  return j.at(key);
}

std::int64_t integer(const json& v, const std::string& where, const std::string& field) {
  if (!v.is_number_integer()) throw Error(where, field, "an integer", brief(v));
  return v.get<std::int64_t>();
}

double number(const json& v, const std::string& where, const std::string& field) {
  if (!v.is_number()) throw Error(where, field, "a number", brief(v));
  return v.get<double>();
}

Eigen::Vector2d vec2(const json& v, const std::string& where, const std::string& field) {
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
    throw Error(where, field, "a list of 2 numbers", brief(v));
  return {v[0].get<double>(), v[1].get<double>()};
}

json vec2_json(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }

// Scores and velocities may be NaN (a new track has no speed yet); JSON writes NaN as null, so
// null reads back as NaN there rather than failing the whole line.
double number_or_nan(const json& v, const std::string& where, const std::string& field) {
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) throw Error(where, field, "a number (or null for NaN)", brief(v));
  return v.get<double>();
}

Eigen::Vector2d vec2_or_nan(const json& v, const std::string& where, const std::string& field) {
  if (!v.is_array() || v.size() != 2)
    throw Error(where, field, "a list of 2 numbers (null for NaN)", brief(v));
  return {number_or_nan(v[0], where, field), number_or_nan(v[1], where, field)};
}

// JSON has no inf or NaN: +inf/-inf are written as the strings "inf"/"-inf", NaN as null.
json range_json(float r) {
  if (std::isnan(r)) return nullptr;
  if (std::isinf(r)) return r > 0 ? "inf" : "-inf";
  return double(r);
}

float range_from_json(const json& v, const std::string& where, const std::string& field) {
  if (v.is_null()) return std::numeric_limits<float>::quiet_NaN();
  if (v.is_number()) return float(v.get<double>());
  if (v.is_string() && v.get<std::string>() == "inf") return std::numeric_limits<float>::infinity();
  if (v.is_string() && v.get<std::string>() == "-inf")
    return -std::numeric_limits<float>::infinity();
  throw Error(where, field, "a number, \"inf\" or null (unknown)", brief(v));
}

json obstacles_json(const std::vector<Obstacle>& list) {
  json a = json::array();
  for (const Obstacle& o : list) a.push_back(to_json(o));
  return a;
}

std::vector<Obstacle> obstacles_from_json(const json& v, const std::string& where,
                                          const std::string& field,
                                          const std::string& default_source) {
  if (!v.is_array()) throw Error(where, field, "a list of obstacles", brief(v));
  std::vector<Obstacle> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back(
        obstacle_from_json(v[i], where, field + "[" + std::to_string(i) + "]", default_source));
  return out;
}

// Reads a JSON Lines file, handing each parsed line to parse(j, "file:line"). Blank lines are
// skipped.
template <class T, class Parse>
std::vector<T> read_jsonl(const std::string& path, const std::string& what,
                          std::vector<std::string>* bad_lines, Parse parse) {
  LineReader in(path, what);
  std::vector<T> out;
  std::string line;
  std::int64_t lines = 0;
  while (in.next(line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(in.line_number());
    if (++lines > limits::kMaxFrames)
      throw Error(where, "", "at most " + std::to_string(limits::kMaxFrames) + " lines", "more");
    try {
      const json j = parse_json(line, where);
      if (!j.is_object()) throw Error(where, "", "one JSON object a line", brief(j));
      out.push_back(parse(j, where));
    } catch (const Error& e) {
      if (!bad_lines) throw;
      bad_lines->push_back(e.what());
    }
  }
  return out;
}

}  // namespace

json to_json(const Obstacle& o) {
  json scores = json::object();
  for (const auto& [name, s] : o.scores) scores[name] = s;
  json polygon = json::array();
  for (const Eigen::Vector2d& p : o.polygon) polygon.push_back(vec2_json(p));
  json visible = json::array();
  for (std::uint8_t v : o.polygon_visible) visible.push_back(v ? 1 : 0);
  json j = {{"id", o.id},
            {"class", std::string(class_name(o.cls))},
            {"scores", std::move(scores)},
            {"source", o.source},
            {"cuboid", to_json(o.cuboid)},
            {"polygon", std::move(polygon)},
            {"polygon_visible", std::move(visible)},
            {"velocity", vec2_json(o.velocity)},
            {"track_age", o.track_age}};
  if (o.clipped) j["clipped"] = true;  // only when set: most obstacles lie inside
  if (o.split) j["split"] = true;      // only when set: a piece of a split detection
  // Window detector fields, only on obstacles that carry a window.
  if (o.window) {
    const WindowBox& w = *o.window;
    j["window"] = {{"box", json::array({w.x0, w.y0, w.x1, w.y1})}, {"score", w.score}};
    j["ground_fallback"] = o.ground_fallback;
  }
  // Tracking fields, only on tracked obstacles (a detector's hypotheses carry none).
  if (!o.track_state.empty()) {
    j["speed"] = std::isnan(o.speed) ? json(nullptr) : json(o.speed);
    j["heading"] = std::isnan(o.heading) ? json(nullptr) : json(o.heading);
    j["track_state"] = o.track_state;
    j["motion"] = o.motion_source;
  }
  // Class vote fields, only where the vote ran (the final list).
  if (o.frame_class) {
    j["frame_class"] = std::string(class_name(*o.frame_class));
    json hist = json::array();
    for (ObjectClass c : o.class_history) hist.push_back(std::string(class_name(c)));
    j["class_history"] = std::move(hist);
  }
  return j;
}

Obstacle obstacle_from_json(const json& j, const std::string& where, const std::string& field,
                            const std::string& default_source) {
  if (!j.is_object()) throw Error(where, field, "an obstacle object", brief(j));
  const std::string p = field + ".";
  Obstacle o;
  o.id = integer(need(j, "id", where, p, "an integer"), where, p + "id");
  const json& cls = need(j, "class", where, p, "a class name");
  const auto c = cls.is_string() ? class_from_name(cls.get<std::string>()) : std::nullopt;
  if (!c)
    throw Error(where, p + "class", "pedestrian, agv, large_obstacle, small_obstacle or structure",
                brief(cls));
  o.cls = *c;
  o.cuboid = cuboid_from_json(need(j, "cuboid", where, p, "a cuboid"), where, p + "cuboid");
  // The rest is optional: early pipelines write no scores, visibility or track age.
  if (j.contains("scores")) {
    const json& s = j["scores"];
    if (!s.is_object())
      throw Error(where, p + "scores", "an object of class name -> score", brief(s));
    for (const auto& [name, v] : s.items())
      o.scores[name] = number_or_nan(v, where, p + "scores." + name);
  }
  o.source = default_source;
  if (j.contains("source")) {
    const json& s = j["source"];
    if (!s.is_string()) throw Error(where, p + "source", "a string (dem, window, both)", brief(s));
    o.source = s.get<std::string>();
  }
  if (j.contains("polygon")) {
    const json& poly = j["polygon"];
    if (!poly.is_array()) throw Error(where, p + "polygon", "a list of [x, y]", brief(poly));
    for (std::size_t i = 0; i < poly.size(); ++i)
      o.polygon.push_back(vec2(poly[i], where, p + "polygon[" + std::to_string(i) + "]"));
  }
  if (j.contains("polygon_visible")) {
    const json& vis = j["polygon_visible"];
    if (!vis.is_array() || vis.size() != o.polygon.size())
      throw Error(where, p + "polygon_visible",
                  "a list of " + std::to_string(o.polygon.size()) + " 0/1 (one per polygon vertex)",
                  brief(vis));
    for (const json& v : vis) {
      if (!v.is_number_integer() && !v.is_boolean())
        throw Error(where, p + "polygon_visible", "0 or 1 per vertex", brief(vis));
      o.polygon_visible.push_back(v.is_boolean() ? v.get<bool>() : v.get<std::int64_t>() != 0);
    }
  }
  if (j.contains("clipped")) {
    const json& flag = j["clipped"];
    if (!flag.is_boolean()) throw Error(where, p + "clipped", "true or false", brief(flag));
    o.clipped = flag.get<bool>();
  }
  if (j.contains("split")) {
    const json& flag = j["split"];
    if (!flag.is_boolean()) throw Error(where, p + "split", "true or false", brief(flag));
    o.split = flag.get<bool>();
  }
  if (j.contains("velocity")) o.velocity = vec2_or_nan(j["velocity"], where, p + "velocity");
  if (j.contains("track_age")) o.track_age = int(integer(j["track_age"], where, p + "track_age"));
  if (j.contains("window")) {
    const json& w = j["window"];
    const json& box = need(w, "box", where, p + "window.", "[x0, y0, x1, y1]");
    if (!box.is_array() || box.size() != 4)
      throw Error(where, p + "window.box", "a list of 4 numbers [x0, y0, x1, y1]", brief(box));
    WindowBox b;
    b.x0 = number(box[0], where, p + "window.box[0]");
    b.y0 = number(box[1], where, p + "window.box[1]");
    b.x1 = number(box[2], where, p + "window.box[2]");
    b.y1 = number(box[3], where, p + "window.box[3]");
    b.score = number_or_nan(need(w, "score", where, p + "window.", "a number"), where,
                            p + "window.score");
    o.window = b;
  }
  if (j.contains("ground_fallback")) {
    const json& g = j["ground_fallback"];
    if (!g.is_boolean()) throw Error(where, p + "ground_fallback", "true or false", brief(g));
    o.ground_fallback = g.get<bool>();
  }
  if (j.contains("speed")) o.speed = number_or_nan(j["speed"], where, p + "speed");
  if (j.contains("heading")) o.heading = number_or_nan(j["heading"], where, p + "heading");
  for (const auto& [key, out] : {std::pair{"track_state", &o.track_state},
                                 std::pair{"motion", &o.motion_source}}) {
    if (!j.contains(key)) continue;
    const json& s = j[key];
    if (!s.is_string()) throw Error(where, p + key, "a string", brief(s));
    *out = s.get<std::string>();
  }
  const auto read_class = [&](const json& v, const std::string& f) {
    const auto got = v.is_string() ? class_from_name(v.get<std::string>()) : std::nullopt;
    if (!got)
      throw Error(where, f, "pedestrian, agv, large_obstacle, small_obstacle or structure",
                  brief(v));
    return *got;
  };
  if (j.contains("frame_class")) o.frame_class = read_class(j["frame_class"], p + "frame_class");
  if (j.contains("class_history")) {
    const json& h = j["class_history"];
    if (!h.is_array()) throw Error(where, p + "class_history", "a list of class names", brief(h));
    for (std::size_t i = 0; i < h.size(); ++i)
      o.class_history.push_back(
          read_class(h[i], p + "class_history[" + std::to_string(i) + "]"));
  }
  return o;
}

json to_json(const ResultFrame& f) {
  json hyp = json::object();
  for (const auto& [name, list] : f.hypotheses) hyp[name] = obstacles_json(list);
  return {{"frame", f.frame},
          {"timestamp_ns", f.timestamp_ns},
          {"obstacles", obstacles_json(f.obstacles)},
          {"hypotheses", std::move(hyp)}};
}

ResultFrame result_frame_from_json(const json& j, const std::string& where) {
  ResultFrame f;
  f.frame = integer(need(j, "frame", where, "", "an integer"), where, "frame");
  f.timestamp_ns = integer(need(j, "timestamp_ns", where, "", "an integer"), where, "timestamp_ns");
  f.obstacles = obstacles_from_json(need(j, "obstacles", where, "", "a list of obstacles"), where,
                                    "obstacles", "dem");
  if (j.contains("hypotheses")) {
    const json& h = j["hypotheses"];
    if (!h.is_object())
      throw Error(where, "hypotheses", "an object of source -> list of obstacles", brief(h));
    for (const auto& [name, list] : h.items())
      f.hypotheses[name] = obstacles_from_json(list, where, "hypotheses." + name, name);
  }
  return f;
}

json to_json(const ScanFrame& s) {
  json ranges = json::array();
  for (float r : s.ranges) ranges.push_back(range_json(r));
  json j = {{"frame", s.frame},
            {"timestamp_ns", s.timestamp_ns},
            {"bearing_step_deg", s.bearing_step_deg},
            {"origin", vec2_json(s.origin)},
            {"ranges", std::move(ranges)}};
  if (!s.free_m.empty()) {
    json free = json::array();
    for (float f : s.free_m) free.push_back(f);
    j["free_m"] = std::move(free);
  }
  return j;
}

ScanFrame scan_frame_from_json(const json& j, const std::string& where) {
  ScanFrame s;
  s.frame = integer(need(j, "frame", where, "", "an integer"), where, "frame");
  s.timestamp_ns = integer(need(j, "timestamp_ns", where, "", "an integer"), where, "timestamp_ns");
  s.bearing_step_deg =
      number(need(j, "bearing_step_deg", where, "", "a number"), where, "bearing_step_deg");
  if (!(s.bearing_step_deg > 0))
    throw Error(where, "bearing_step_deg", "a positive number", brief(j["bearing_step_deg"]));
  if (j.contains("origin")) s.origin = vec2(j["origin"], where, "origin");
  const json& r = need(j, "ranges", where, "", "a list of ranges");
  if (!r.is_array()) throw Error(where, "ranges", "a list of ranges", brief(r));
  s.ranges.reserve(r.size());
  for (std::size_t i = 0; i < r.size(); ++i)
    s.ranges.push_back(range_from_json(r[i], where, "ranges[" + std::to_string(i) + "]"));
  if (j.contains("free_m")) {
    const json& f = j["free_m"];
    if (!f.is_array() || f.size() != r.size())
      throw Error(where, "free_m", "a list of " + std::to_string(r.size()) + " ranges (one a bearing)", brief(f));
    s.free_m.reserve(f.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double v = number(f[i], where, "free_m[" + std::to_string(i) + "]");
      if (!(v >= 0) || !std::isfinite(v))
        throw Error(where, "free_m[" + std::to_string(i) + "]", "a finite range >= 0 (m)", brief(f[i]));
      s.free_m.push_back(static_cast<float>(v));
    }
  }
  return s;
}

json to_json(const RunTiming& t) {
  json stages = json::object();
  for (const auto& [name, s] : t.stages)
    stages[name] = {{"median_ms", s.median_ms}, {"p95_ms", s.p95_ms}, {"max_ms", s.max_ms}};
  return {{"frames", t.frames}, {"fps", t.fps}, {"stages", std::move(stages)}};
}

RunTiming run_timing_from_json(const json& j, const std::string& where) {
  RunTiming t;
  t.frames = integer(need(j, "frames", where, "", "an integer"), where, "frames");
  t.fps = number(need(j, "fps", where, "", "a number"), where, "fps");
  const json& stages = need(j, "stages", where, "", "an object of stage -> timing");
  if (!stages.is_object())
    throw Error(where, "stages", "an object of stage -> timing", brief(stages));
  for (const auto& [name, s] : stages.items()) {
    const std::string p = "stages." + name + ".";
    StageTiming st;
    st.median_ms = number(need(s, "median_ms", where, p, "a number"), where, p + "median_ms");
    st.p95_ms = number(need(s, "p95_ms", where, p, "a number"), where, p + "p95_ms");
    st.max_ms = number(need(s, "max_ms", where, p, "a number"), where, p + "max_ms");
    t.stages[name] = st;
  }
  return t;
}

JsonlWriter::JsonlWriter(std::filesystem::path path, bool append) : path_(std::move(path)) {
  fd_ = open_output_fd(path_, append);
  const off_t end = ::lseek(fd_, 0, SEEK_END);
  size_ = end > 0 ? std::int64_t(end) : 0;
}

JsonlWriter::~JsonlWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void JsonlWriter::write(const json& j) {
  if (failed_)
    throw WriteError(path_.string(), "", "room to write a line", "an earlier write failed");
  const std::string line = dump_json(j) + "\n";
  const char* p = line.data();
  std::size_t left = line.size();
  int err = 0;
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : ENOSPC;
      break;
    }
    p += n;
    left -= std::size_t(n);
  }
  if (err != 0) {
    failed_ = true;
    // Cut off the part of the line that was written (fails harmlessly on a device or a pipe).
    [[maybe_unused]] const int cut = ::ftruncate(fd_, off_t(size_));
    throw WriteError(path_.string(), "", "room to write a line", std::strerror(err));
  }
  size_ += std::int64_t(line.size());
  ++lines_;
}

std::vector<ResultFrame> read_obstacles(const std::string& path,
                                        std::vector<std::string>* bad_lines) {
  return read_jsonl<ResultFrame>(path, "an obstacles.jsonl file", bad_lines,
                                 result_frame_from_json);
}

std::vector<ScanFrame> read_scan(const std::string& path, std::vector<std::string>* bad_lines) {
  return read_jsonl<ScanFrame>(path, "a scan.jsonl file", bad_lines, scan_frame_from_json);
}

void write_timing(const std::string& path, const RunTiming& t) { write_json_atomic(path, to_json(t)); }

RunTiming read_timing(const std::string& path) {
  const json j =
      parse_json(read_text_file(path, "a timing.json file", limits::kMaxSmallJsonBytes), path);
  if (!j.is_object()) throw Error(path, "", "a JSON object", brief(j));
  return run_timing_from_json(j, path);
}

}  // namespace omni
