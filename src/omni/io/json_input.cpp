#include "omni/io/json_input.hpp"

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"

namespace omni {

nlohmann::json parse_json(std::string_view text, const std::string& where) {
  if (json_nesting_depth(text) > limits::kMaxNestingDepth)
    throw Error(where, "",
                "JSON nested at most " + std::to_string(limits::kMaxNestingDepth) + " levels",
                "deeper nesting");
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where, "", "valid JSON", truncate_for_message(e.what(), 200));
  }
}

std::string brief(const nlohmann::json& v) {
  // A huge array or object is described by its size rather than printed.
  if ((v.is_array() || v.is_object()) && v.size() > 64)
    return std::string(v.is_array() ? "a list of " : "an object of ") + std::to_string(v.size()) +
           (v.is_array() ? " values" : " keys");
  return truncate_for_message(v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

}  // namespace omni
