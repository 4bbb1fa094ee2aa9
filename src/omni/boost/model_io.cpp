// The boosted model file: one JSON document (nlohmann-json), docs/formats.md "Boosted model".
// Floats are written as the shortest decimal that reads back the same double, so a float
// survives save and load bit for bit; +inf thresholds (nodes that do not split) are null.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "omni/boost/model.hpp"
#include "omni/core/error.hpp"

namespace omni {
namespace {

constexpr const char* kFormatName = "omnistereo-boosted-model";
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t(1) << 30;  // 1 GiB
constexpr int kMaxTrees = 1 << 20;
constexpr int kMaxFeatures = 1 << 24;

const nlohmann::json& member(const nlohmann::json& doc, const char* key, const std::string& file) {
  const auto it = doc.find(key);
  if (it == doc.end()) throw Error(file, key, "a field '" + std::string(key) + "'", "none");
  return *it;
}

std::int64_t read_int(const nlohmann::json& doc, const char* key, const std::string& file,
                      std::int64_t lo, std::int64_t hi) {
  const nlohmann::json& v = member(doc, key, file);
  if (!v.is_number_integer())
    throw Error(file, key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
                v.dump());
  const std::int64_t i = v.get<std::int64_t>();
  if (i < lo || i > hi)
    throw Error(file, key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
                std::to_string(i));
  return i;
}

const nlohmann::json& read_array(const nlohmann::json& doc, const char* key,
                                 const std::string& field, const std::string& file,
                                 std::size_t size) {
  const nlohmann::json& v = member(doc, key, file);
  if (!v.is_array() || v.size() != size)
    throw Error(file, field, "an array of " + std::to_string(size) + " numbers",
                v.is_array() ? std::to_string(v.size()) + " entries" : std::string(v.type_name()));
  return v;
}

// A finite float, or (null_is_inf) null for +inf.
float read_float(const nlohmann::json& v, const std::string& field, const std::string& file,
                 bool null_is_inf) {
  if (null_is_inf && v.is_null()) return std::numeric_limits<float>::infinity();
  if (!v.is_number())
    throw Error(file, field, null_is_inf ? "a number or null" : "a number", v.dump());
  const double d = v.get<double>();
  if (!std::isfinite(d) || std::fabs(d) > double(std::numeric_limits<float>::max()))
    throw Error(file, field, "a finite float", v.dump());
  return float(d);
}

nlohmann::json float_or_null(float v) {
  if (std::isinf(v) && v > 0) return nullptr;
  return double(v);
}

}  // namespace

nlohmann::json BoostModel::to_json() const {
  nlohmann::json doc;
  doc["format"] = kFormatName;
  doc["format_version"] = kFormatVersion;
  doc["variant"] = to_string(variant_);
  doc["depth"] = depth_;
  doc["num_trees"] = num_trees_;
  doc["num_features"] = num_features_;
  doc["layout"] = layout_;
  doc["info"] = info_;
  nlohmann::json f = nlohmann::json::array(), thr = nlohmann::json::array(),
                 leaf = nlohmann::json::array(), casc = nlohmann::json::array();
  for (std::int32_t v : features_) f.push_back(v);
  for (float v : thresholds_) thr.push_back(float_or_null(v));
  for (float v : leaves_) leaf.push_back(double(v));
  for (float v : cascade_) casc.push_back(double(v));
  doc["trees"] = {{"feature", std::move(f)}, {"threshold", std::move(thr)},
                  {"leaf", std::move(leaf)}};
  doc["cascade"] = std::move(casc);
  return doc;
}

BoostModel BoostModel::from_json(const nlohmann::json& doc, const std::string& file) {
  if (!doc.is_object()) throw Error(file, "", "a JSON object (a boosted model)", doc.type_name());
  const nlohmann::json& format = member(doc, "format", file);
  if (!format.is_string() || format.get<std::string>() != kFormatName)
    throw Error(file, "format", std::string("\"") + kFormatName + "\"", format.dump());
  const std::int64_t version = read_int(doc, "format_version", file, 1, 1 << 30);
  if (version != kFormatVersion)
    throw Error(file, "format_version", std::to_string(kFormatVersion) + " (this build reads it)",
                std::to_string(version));
  const nlohmann::json& variant = member(doc, "variant", file);
  if (!variant.is_string()) throw Error(file, "variant", "real or discrete", variant.dump());
  BoostModel m(parse_boost_variant(variant.get<std::string>(), file),
               int(read_int(doc, "depth", file, 1, kMaxDepth)),
               int(read_int(doc, "num_features", file, 1, kMaxFeatures)),
               nlohmann::json::object());
  const int n = int(read_int(doc, "num_trees", file, 0, kMaxTrees));
  const nlohmann::json& layout = member(doc, "layout", file);
  if (!layout.is_object()) throw Error(file, "layout", "a JSON object", layout.type_name());
  m.layout_ = layout;
  if (const auto it = doc.find("info"); it != doc.end()) {
    if (!it->is_object()) throw Error(file, "info", "a JSON object", it->type_name());
    m.info_ = *it;
  }
  const nlohmann::json& trees = member(doc, "trees", file);
  if (!trees.is_object()) throw Error(file, "trees", "a JSON object", trees.type_name());
  const std::size_t nodes = std::size_t(n) * m.nodes_per_tree();
  const std::size_t leaves = std::size_t(n) * m.leaves_per_tree();
  const nlohmann::json& f = read_array(trees, "feature", "trees.feature", file, nodes);
  const nlohmann::json& thr = read_array(trees, "threshold", "trees.threshold", file, nodes);
  const nlohmann::json& leaf = read_array(trees, "leaf", "trees.leaf", file, leaves);
  m.features_.resize(nodes);
  m.thresholds_.resize(nodes);
  m.leaves_.resize(leaves);
  for (std::size_t i = 0; i < nodes; ++i) {
    const std::string field = "trees.feature[" + std::to_string(i) + "]";
    if (!f[i].is_number_integer())
      throw Error(file, field, "an integer feature index", f[i].dump());
    const std::int64_t v = f[i].get<std::int64_t>();
    if (v < 0 || v >= m.num_features_)
      throw Error(file, field, "a feature index in [0, " + std::to_string(m.num_features_) + ")",
                  std::to_string(v));
    m.features_[i] = std::int32_t(v);
    m.thresholds_[i] =
        read_float(thr[i], "trees.threshold[" + std::to_string(i) + "]", file, true);
  }
  for (std::size_t i = 0; i < leaves; ++i)
    m.leaves_[i] = read_float(leaf[i], "trees.leaf[" + std::to_string(i) + "]", file, false);
  m.num_trees_ = n;
  const nlohmann::json& casc = member(doc, "cascade", file);
  if (!casc.is_array() || (!casc.empty() && casc.size() != std::size_t(n)))
    throw Error(file, "cascade", "an array of 0 or " + std::to_string(n) + " numbers",
                casc.is_array() ? std::to_string(casc.size()) + " entries"
                                : std::string(casc.type_name()));
  m.cascade_.resize(casc.size());
  for (std::size_t i = 0; i < casc.size(); ++i)
    m.cascade_[i] = read_float(casc[i], "cascade[" + std::to_string(i) + "]", file, false);
  return m;
}

void BoostModel::save(const std::string& path) const {
  const std::string text = to_json().dump() + "\n";
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(path, "", "a writable file");
  out.write(text.data(), std::streamsize(text.size()));
  out.close();
  if (!out) throw Error(path, "", "a writable file (write failed)");
}

BoostModel BoostModel::load_any(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path, "", "a readable boosted model file", ec.message());
  if (bytes > kMaxFileBytes)
    throw Error(path, "", "a model file of at most 1 GiB", std::to_string(bytes) + " bytes");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "", "a readable boosted model file");
  std::string text(bytes, '\0');
  in.read(text.data(), std::streamsize(bytes));
  if (!in) throw Error(path, "", "a readable boosted model file (read failed)");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(path, "", "a JSON document (a boosted model)",
                "a parse error at byte " + std::to_string(e.byte));
  }
  // Bound the claimed size by the file's before the arrays are read: every tree takes at least
  // 2 bytes per number ("0,") in the file.
  if (doc.is_object()) {
    const auto it = doc.find("num_trees"), dt = doc.find("depth");
    if (it != doc.end() && it->is_number_integer() && dt != doc.end() && dt->is_number_integer()) {
      const std::int64_t n = it->get<std::int64_t>(), d = dt->get<std::int64_t>();
      if (d >= 1 && d <= kMaxDepth && n > 0) {
        const std::uintmax_t numbers_per_tree = std::uintmax_t(3) * ((1u << d) - 1) + (1u << d);
        if (std::uintmax_t(n) > bytes / (2 * numbers_per_tree))
          throw Error(path, "num_trees",
                      "at most " + std::to_string(bytes / (2 * numbers_per_tree)) +
                          " trees in a file of " + std::to_string(bytes) + " bytes",
                      std::to_string(n));
      }
    }
  }
  return from_json(doc, path);
}

BoostModel BoostModel::load(const std::string& path, const nlohmann::json& expected_layout) {
  BoostModel m = load_any(path);
  if (m.layout_ != expected_layout)
    throw Error(path, "layout",
                "the feature layout the caller expects, " + expected_layout.dump(),
                "the model's " + m.layout_.dump());
  return m;
}

}  // namespace omni
