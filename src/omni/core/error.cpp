#include "omni/core/error.hpp"

namespace omni {
namespace {
std::string compose(const std::string& file, const std::string& field, const std::string& expected,
                    const std::string& got) {
  std::string msg;
  if (!file.empty()) msg += file + ": ";
  if (!field.empty()) msg += "'" + field + "': ";
  msg += "expected " + expected;
  if (!got.empty()) msg += ", got " + got;
  return msg;
}
}  // namespace

Error::Error(std::string file, std::string field, std::string expected, std::string got)
    : std::runtime_error(compose(file, field, expected, got)),
      file_(std::move(file)),
      field_(std::move(field)),
      expected_(std::move(expected)) {}

namespace detail {
CheckMessage::CheckMessage(const char* cond, const char* file, int line) {
  out_ << file << ":" << line << ": check failed: " << cond << " ";
}
CheckMessage::~CheckMessage() noexcept(false) { throw CheckFailure(out_.str()); }
}  // namespace detail
}  // namespace omni
