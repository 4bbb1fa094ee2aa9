#include "omni/core/options.hpp"

#include "omni/core/input_limits.hpp"
#include "omni/core/yaml_input.hpp"

namespace omni {
namespace detail {

std::string where(const std::string& file, const YAML::Node& node) {
  std::string s = file;
  if (node.Mark().line >= 0) s += (s.empty() ? "line " : ":") + std::to_string(node.Mark().line + 1);
  return s;
}

std::string yaml_type_name(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar: return quote_for_message(node.Scalar());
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
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "(a non-scalar key)";
    if (known.count(key)) continue;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw Error(where(file_, kv.first), prefix_ + truncate_for_message(key), "one of the known keys (" + list + ")",
                "an unknown key");
  }
}

}  // namespace detail

YAML::Node load_yaml_file(const std::string& path) {
  return load_yaml_path(path, "a readable YAML file");
}

}  // namespace omni
