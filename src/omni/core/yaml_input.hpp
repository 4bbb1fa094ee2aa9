#pragma once
// YAML from outside, parsed with bounds (yaml-cpp): a first pass over the parser's events (no
// node tree is built) rejects, with the file and line, what yaml-cpp would accept but the readers
// must not: nesting deeper than limits::kMaxNestingDepth, more than limits::kMaxYamlNodes nodes
// once aliases are expanded (an alias bomb), an alias inside the node it names, a key given twice
// in one mapping, and a second document. Only then is the node tree built.
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>

#include "omni/core/input_limits.hpp"

namespace omni {

// Parses text (the contents of file, which names the source in errors). Throws omni::Error.
YAML::Node parse_yaml(const std::string& text, const std::string& file);

// The checks of parse_yaml without building a tree (syntax, nesting, at most max_nodes nodes,
// duplicate keys, one document): used to vet OpenCV FileStorage YAML before OpenCV parses it,
// since OpenCV 4.6's YAML parser loops for ever on some invalid text (found by fuzz_rig_yaml:
// "%YAML:1.\n---!: []}\n-"). A leading OpenCV "%YAML:1.x" line is read as "%YAML 1.x".
void check_yaml_text(const std::string& text, const std::string& file,
                     std::size_t max_nodes = limits::kMaxYamlNodes);

// read_text_file (limits::kMaxConfigBytes) then parse_yaml.
YAML::Node load_yaml_path(const std::string& path, const std::string& expected = "a YAML file");

}  // namespace omni
