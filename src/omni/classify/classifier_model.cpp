#include "omni/classify/classifier_model.hpp"

#include <fstream>

#include "omni/classify/geometry_features.hpp"
#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"

namespace omni {

void ClassifierModel::features(BowFeatureExtractor& extractor, const cv::Mat& image,
                               const ObstacleShape& shape, float* out) const {
  extractor.compute(image, out);
  geometry_features(geometry, shape, out + num_histogram_features());
}

namespace {

constexpr std::uintmax_t kMaxModelBytes = 256u << 20;

const nlohmann::json& member(const nlohmann::json& doc, const char* key, const std::string& file,
                             const std::string& expected) {
  const auto it = doc.find(key);
  if (it == doc.end()) throw Error(file, key, expected, "nothing (the key is missing)");
  return *it;
}

template <class T>
T number(const nlohmann::json& layout, const char* key, const std::string& file, double lo,
         double hi) {
  const std::string field = std::string("layout.") + key;
  const auto it = layout.find(key);
  if (it == layout.end() || !it->is_number())
    throw Error(file, field,
                "a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  const double v = it->get<double>();
  if (!(v >= lo && v <= hi))
    throw Error(file, field, "a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
                it->dump());
  if constexpr (std::is_integral_v<T>) {
    if (!it->is_number_integer()) throw Error(file, field, "an integer", it->dump());
  }
  return it->get<T>();
}

}  // namespace

nlohmann::json ClassifierModel::to_json() const {
  nlohmann::json doc;
  doc["format"] = kFormat;
  doc["format_version"] = kFormatVersion;
  doc["layout"] = layout();
  doc["codebook"] = codebook.to_json();
  doc["pedestrian"] = pedestrian.to_json();
  doc["agv"] = agv.to_json();
  doc["info"] = info;
  return doc;
}

void ClassifierModel::save(const std::string& path) const {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(path, "", "a writable file");
  out << to_json().dump() << "\n";
  out.close();
  if (!out) throw Error(path, "", "a writable file (write failed)");
}

ClassifierModel ClassifierModel::from_json(const nlohmann::json& doc, const std::string& file) {
  if (!doc.is_object()) throw Error(file, "", "a JSON object (an obstacle classifier model)");
  const nlohmann::json& format = member(doc, "format", file, std::string("\"") + kFormat + "\"");
  if (format != kFormat)
    throw Error(file, "format", std::string("\"") + kFormat + "\"", format.dump());
  const nlohmann::json& version = member(doc, "format_version", file, "1");
  if (!version.is_number_integer() || version.get<std::int64_t>() != kFormatVersion)
    throw Error(file, "format_version", std::to_string(kFormatVersion) + " (this build reads it)",
                version.dump());
  const nlohmann::json& layout = member(doc, "layout", file, "the feature layout (an object)");
  if (!layout.is_object()) throw Error(file, "layout", "an object", layout.dump());
  if (layout.value("kind", std::string()) != "bow-hog")
    throw Error(file, "layout.kind", "\"bow-hog\"",
                layout.contains("kind") ? layout["kind"].dump() : "nothing");
  ClassifierModel m;
  m.image.size_px = number<int>(layout, "image_px", file, 16, 256);
  m.image.margin = number<double>(layout, "image_margin", file, 0, 1);
  m.descriptor.cell_px = number<int>(layout, "cell_px", file, 2, 16);
  m.descriptor.stride_px = number<int>(layout, "stride_px", file, 1, 8);
  m.descriptor.norm_eps = number<double>(layout, "norm_eps", file, 1e-300, 100);
  const int words = number<int>(layout, "words", file, 2, 1024);
  m.codebook = Codebook::from_json(member(doc, "codebook", file, "the codebook"), file, "codebook");
  if (m.codebook.words() != words)
    throw Error(file, "codebook", std::to_string(words) + " centres (layout.words)",
                std::to_string(m.codebook.words()));
  if (const auto g = layout.find("geometry"); g != layout.end()) {
    if (!g->is_array() || g->empty())
      throw Error(file, "layout.geometry", "a non-empty list of geometry feature names", g->dump());
    for (const auto& n : *g) {
      if (!n.is_string())
        throw Error(file, "layout.geometry", "names (strings)", n.dump());
      m.geometry.push_back(n.get<std::string>());
    }
    if (!valid_geometry_features(m.geometry))
      throw Error(file, "layout.geometry",
                  "distinct names among " + nlohmann::json(geometry_feature_names()).dump(),
                  g->dump());
  }
  // Everything else in the layout (cells, orientations, regions, feature order, num_features)
  // must be what this code computes.
  const nlohmann::json expected = m.layout();
  if (layout != expected)
    throw Error(file, "layout", "the layout this build computes, " + expected.dump(),
                layout.dump());
  for (const char* name : {"pedestrian", "agv"}) {
    BoostModel b =
        BoostModel::from_json(member(doc, name, file, "a boosted model"), file + " (" + name + ")");
    if (b.layout() != expected)
      throw Error(file, std::string(name) + ".layout", "the file's layout " + expected.dump(),
                  b.layout().dump());
    if (b.num_features() != m.num_features())
      throw Error(file, std::string(name) + ".num_features", std::to_string(m.num_features()),
                  std::to_string(b.num_features()));
    (std::string(name) == "pedestrian" ? m.pedestrian : m.agv) = std::move(b);
  }
  if (const auto it = doc.find("info"); it != doc.end() && it->is_object()) m.info = *it;
  return m;
}

ClassifierModel ClassifierModel::load(const std::string& path) {
  const std::string text = read_text_file(path, "an obstacle classifier model", kMaxModelBytes);
  if (json_nesting_depth(text) > limits::kMaxNestingDepth)
    throw Error(path, "", "a JSON document nested at most 64 deep");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(path, "", "a JSON document (an obstacle classifier model)",
                "a parse error at byte " + std::to_string(e.byte));
  }
  return from_json(doc, path);
}

}  // namespace omni
