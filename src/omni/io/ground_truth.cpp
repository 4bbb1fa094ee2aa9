#include "omni/io/ground_truth.hpp"


#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/io/json_input.hpp"

namespace omni {

using nlohmann::json;

namespace {

const json& need(const json& j, const char* key, const std::string& where, const std::string& field,
                 const char* expected) {
  if (!j.is_object() || !j.contains(key)) throw Error(where, field + key, expected, "nothing (missing)");
  return j.at(key);
}

double number(const json& j, const char* key, const std::string& where, const std::string& field) {
  const json& v = need(j, key, where, field, "a number");
  if (!v.is_number()) throw Error(where, field + key, "a number", brief(v));
  return v.get<double>();
}

template <int N>
Eigen::Matrix<double, N, 1> vec(const json& j, const char* key, const std::string& where,
                                const std::string& field) {
  const std::string expected = "a list of " + std::to_string(N) + " numbers";
  const json& v = need(j, key, where, field, expected.c_str());
  if (!v.is_array() || v.size() != N) throw Error(where, field + key, expected, brief(v));
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) {
    if (!v[i].is_number()) throw Error(where, field + key, expected, brief(v));
    out[i] = v[i].get<double>();
  }
  return out;
}

json vec_json(const auto& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

}  // namespace

json to_json(const Cuboid& c) {
  return {{"center", vec_json(c.center)}, {"size", vec_json(c.size)}, {"yaw", c.yaw}};
}

Cuboid cuboid_from_json(const json& j, const std::string& where, const std::string& field) {
  const std::string f = field + ".";
  Cuboid c;
  c.center = vec<3>(j, "center", where, f);
  c.size = vec<3>(j, "size", where, f);
  c.yaw = number(j, "yaw", where, f);
  if ((c.size.array() < 0).any()) throw Error(where, f + "size", "non-negative sizes");
  return c;
}

json to_json(const GtFrame& f) {
  json objects = json::array();
  for (const GtObject& o : f.objects) {
    json jo = {{"id", o.id},
               {"class", std::string(class_name(o.cls))},
               {"cuboid", to_json(o.cuboid)},
               {"velocity", vec_json(o.velocity)},
               {"visible", {{"left", o.visible_left}, {"right", o.visible_right}}}};
    if (o.image_box_left)
      jo["image_box_left"] = {{"center", vec_json(o.image_box_left->center)},
                              {"size", vec_json(o.image_box_left->size)},
                              {"angle_deg", o.image_box_left->angle_deg}};
    objects.push_back(std::move(jo));
  }
  return {{"frame", f.frame},
          {"timestamp_ns", f.timestamp_ns},
          {"ego", {{"position", vec_json(f.ego.position)}, {"yaw", f.ego.yaw}, {"velocity", vec_json(f.ego.velocity)}}},
          {"objects", std::move(objects)}};
}

GtFrame gt_frame_from_json(const json& j, const std::string& where) {
  GtFrame f;
  const json& fr = need(j, "frame", where, "", "an integer");
  const json& ts = need(j, "timestamp_ns", where, "", "an integer");
  if (!fr.is_number_integer()) throw Error(where, "frame", "an integer", brief(fr));
  if (!ts.is_number_integer()) throw Error(where, "timestamp_ns", "an integer", brief(ts));
  f.frame = fr.get<std::int64_t>();
  f.timestamp_ns = ts.get<std::int64_t>();
  if (j.contains("ego")) {
    const json& e = j["ego"];
    f.ego.position = vec<3>(e, "position", where, "ego.");
    f.ego.yaw = number(e, "yaw", where, "ego.");
    f.ego.velocity = vec<2>(e, "velocity", where, "ego.");
  }
  const json& objs = need(j, "objects", where, "", "a list of objects");
  if (!objs.is_array()) throw Error(where, "objects", "a list of objects", brief(objs));
  for (std::size_t i = 0; i < objs.size(); ++i) {
    const json& o = objs[i];
    const std::string p = "objects[" + std::to_string(i) + "].";
    GtObject g;
    const json& id = need(o, "id", where, p, "an integer");
    if (!id.is_number_integer()) throw Error(where, p + "id", "an integer", brief(id));
    g.id = id.get<std::int64_t>();
    const json& cls = need(o, "class", where, p, "a class name");
    const auto c = cls.is_string() ? class_from_name(cls.get<std::string>()) : std::nullopt;
    if (!c)
      throw Error(where, p + "class", "pedestrian, agv, large_obstacle, small_obstacle or structure",
                  brief(cls));
    g.cls = *c;
    g.cuboid = cuboid_from_json(need(o, "cuboid", where, p, "a cuboid"), where, p + "cuboid");
    g.velocity = vec<2>(o, "velocity", where, p);
    const json& vis = need(o, "visible", where, p, "{\"left\", \"right\"}");
    g.visible_left = number(vis, "left", where, p + "visible.");
    g.visible_right = number(vis, "right", where, p + "visible.");
    if (o.contains("image_box_left")) {
      const json& b = o["image_box_left"];
      const std::string bp = p + "image_box_left.";
      g.image_box_left = RotatedBox{vec<2>(b, "center", where, bp), vec<2>(b, "size", where, bp),
                                    number(b, "angle_deg", where, bp)};
    }
    f.objects.push_back(std::move(g));
  }
  return f;
}

std::vector<GtFrame> read_gt_objects(const std::string& path) {
  LineReader in(path, "a gt/objects.jsonl file");
  std::vector<GtFrame> frames;
  std::string line;
  while (in.next(line)) {
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(in.line_number());
    if (std::int64_t(frames.size()) >= limits::kMaxFrames)
      throw Error(where, "", "at most " + std::to_string(limits::kMaxFrames) + " lines", "more");
    const json j = parse_json(line, where);
    if (!j.is_object()) throw Error(where, "", "one JSON object a line", brief(j));
    frames.push_back(gt_frame_from_json(j, where));
  }
  return frames;
}

}  // namespace omni
