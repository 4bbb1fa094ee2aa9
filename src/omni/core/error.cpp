#include "omni/core/error.hpp"

namespace omni {
namespace {
std::string compose(const std::string& file, const std::string& field, const std::string& expected,
                    const std::string& got) {
  std::string msg;
  if (!file.empty()) msg.append(file).append(": ");
  if (!field.empty()) msg.append("'").append(field).append("': ");
  msg.append("expected ").append(expected);
  // What was found comes from outside and may be huge: at most kMaxGot characters of it.
  constexpr std::size_t kMaxGot = 200;
  if (!got.empty()) {
    msg.append(", got ").append(got, 0, kMaxGot);
    if (got.size() > kMaxGot)
      msg.append("... (").append(std::to_string(got.size())).append(" characters)");
  }
  return msg;
}
}  // namespace

Error::Error(std::string file, std::string field, std::string expected, std::string got)
    : std::runtime_error(compose(file, field, expected, got)),
      file_(std::move(file)),
      field_(std::move(field)),
      expected_(std::move(expected)),
      got_(std::move(got)) {}

namespace detail {
CheckMessage::CheckMessage(const char* cond, const char* file, int line) {
  out_ << file << ":" << line << ": check failed: " << cond << " ";
}
CheckMessage::~CheckMessage() noexcept(false) { throw CheckFailure(out_.str()); }
}  // namespace detail
}  // namespace omni
