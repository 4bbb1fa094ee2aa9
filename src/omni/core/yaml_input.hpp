#pragma once
// YAML from outside, parsed with bounds (yaml-cpp): a first pass over the parser's events (no
// node tree is built) rejects, with the file and line, what yaml-cpp would accept but the readers
// must not: nesting deeper than limits::kMaxNestingDepth, more than limits::kMaxYamlNodes nodes
// once aliases are expanded (an alias bomb), an alias inside the node it names, a key given twice
// in one mapping, and a second document. Only then is the node tree built.
#include <yaml-cpp/yaml.h>

#include <string>

namespace omni {

// Parses text (the contents of file, which names the source in errors). Throws omni::Error.
YAML::Node parse_yaml(const std::string& text, const std::string& file);

// read_text_file (limits::kMaxConfigBytes) then parse_yaml.
YAML::Node load_yaml_path(const std::string& path, const std::string& expected = "a YAML file");

}  // namespace omni
