#pragma once
// JSON from outside (nlohmann-json), parsed with bounds: nesting is checked on the text before
// parsing (limits::kMaxNestingDepth), because nlohmann's printer and destructor recurse per level;
// values echoed in messages are cut short (brief).
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace omni {

// Parses one JSON text; throws omni::Error(where, "", "JSON ...") on a syntax error or nesting
// deeper than limits::kMaxNestingDepth.
nlohmann::json parse_json(std::string_view text, const std::string& where);

// A value for an error message: its JSON text cut to 80 characters.
std::string brief(const nlohmann::json& v);

}  // namespace omni
