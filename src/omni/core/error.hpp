#pragma once
// Errors: invalid input from outside (files, options, images) is an omni::Error naming the file,
// the field and what was expected; programming errors are caught by OMNI_CHECK (always on).
#include <sstream>
#include <stdexcept>
#include <string>

namespace omni {

class Error : public std::runtime_error {
 public:
  // file: the path (or "" when not from a file); field: the key, line or argument at fault;
  // expected: what a valid value looks like.
  Error(std::string file, std::string field, std::string expected, std::string got = "");

  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }
  const std::string& expected() const { return expected_; }
  const std::string& got() const { return got_; }

 private:
  std::string file_, field_, expected_, got_;
};

// A broken invariant inside the library: a bug, not bad input.
class CheckFailure : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace detail {
class CheckMessage {
 public:
  CheckMessage(const char* cond, const char* file, int line);
  [[noreturn]] ~CheckMessage() noexcept(false);
  template <class T>
  CheckMessage& operator<<(const T& v) {
    out_ << v;
    return *this;
  }

 private:
  std::ostringstream out_;
};
}  // namespace detail

}  // namespace omni

// OMNI_CHECK(cond) << "context"; throws omni::CheckFailure when cond is false, in every build type.
#define OMNI_CHECK(cond) \
  if (cond) {            \
  } else                 \
    ::omni::detail::CheckMessage(#cond, __FILE__, __LINE__)
