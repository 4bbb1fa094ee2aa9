#include "omni/core/options.hpp"

#include <filesystem>

namespace omni {
namespace detail {

std::string where(const std::string& file, const YAML::Node& node) {
  std::string s = file;
  if (node.Mark().line >= 0) s += (s.empty() ? "line " : ":") + std::to_string(node.Mark().line + 1);
  return s;
}

std::string yaml_type_name(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Null: return "nothing";
    default: return "an undefined value";
  }
}

void Loader::fail(const YAML::Node& n, const std::string& field,
                  const std::string& expected) const {
  throw Error(where(file_, n), field, expected, yaml_type_name(n));
}

void Loader::reject_unknown() const {
  const auto& known = seen_;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (known.count(key)) continue;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw Error(where(file_, kv.first), prefix_ + key, "one of the known keys (" + list + ")",
                "an unknown key");
  }
}

}  // namespace detail

YAML::Node load_yaml_file(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path, "", "a readable YAML file", "no such file");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw Error(path + ":" + std::to_string(e.mark.line + 1), "", "valid YAML", e.msg);
  }
}

}  // namespace omni
