#pragma once
// Options structs load from YAML with unknown-key rejection and dump back to YAML.
//
// An options struct lists its fields once, in a visit() member, and checks its ranges in check():
//
//   struct SgmOptions {
//     int max_disparity = 128;  // px, multiple of 16
//     template <class V> void visit(V& v) { v("max_disparity", max_disparity, "px, multiple of 16"); }
//     void check() const { require(max_disparity % 16 == 0, "max_disparity", "a multiple of 16"); }
//   };
//
// Fields may be bool, integers, floating point, std::string, std::vector / std::array of those,
// or nested options structs (which are visited recursively; their check() runs too).
#include <yaml-cpp/yaml.h>

#include <array>
#include <charconv>
#include <cmath>
#include <concepts>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "omni/core/error.hpp"

namespace omni {

// Throws Error(field, expected) when ok is false; use inside check().
inline void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw Error("", field, expected);
}

namespace detail {
struct NullVisitor {
  template <class T>
  void operator()(const char*, T&, const char* = "") {}
};
}  // namespace detail

template <class T>
concept OptionsStruct = requires(T t, detail::NullVisitor v) {
  t.visit(v);
  t.check();
};

namespace detail {

template <class T>
struct IsSequence : std::false_type {};
template <class U>
struct IsSequence<std::vector<U>> : std::true_type {};
template <class U, std::size_t N>
struct IsSequence<std::array<U, N>> : std::true_type {};

std::string where(const std::string& file, const YAML::Node& node);
std::string yaml_type_name(const YAML::Node& node);

template <class T>
std::string type_name() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  else if constexpr (std::is_integral_v<T>) return "an integer";
  else if constexpr (std::is_floating_point_v<T>) return "a number";
  else if constexpr (std::is_same_v<T, std::string>) return "a string";
  else if constexpr (IsSequence<T>::value) return "a list";
  else return "a mapping";
}

class Loader {
 public:
  Loader(const YAML::Node& node, std::string file, std::string prefix)
      : node_(node), file_(std::move(file)), prefix_(std::move(prefix)) {}

  template <class T>
  void operator()(const char* key, T& value, const char* = "") {
    seen_.insert(key);
    const YAML::Node child = node_[key];
    if (!child) return;
    read(child, prefix_ + key, value);
  }

  // Throws for the first key of the node that no field visited.
  void reject_unknown() const;

  template <class T>
  void read(const YAML::Node& n, const std::string& field, T& value) {
    if constexpr (OptionsStruct<T>) {
      if (!n.IsMap()) fail(n, field, "a mapping");
      Loader sub(n, file_, field.empty() ? "" : field + ".");
      value.visit(sub);
      sub.reject_unknown();
    } else if constexpr (IsSequence<T>::value) {
      if (!n.IsSequence()) fail(n, field, type_name<T>());
      using U = typename T::value_type;
      if constexpr (std::is_same_v<T, std::vector<U>>) {
        value.resize(n.size());
      } else if (n.size() != value.size()) {
        fail(n, field, "a list of " + std::to_string(value.size()) + " values");
      }
      for (std::size_t i = 0; i < n.size(); ++i)
        read(n[i], field + "[" + std::to_string(i) + "]", value[i]);
    } else {
      if (!n.IsScalar()) fail(n, field, type_name<T>());
      try {
        value = n.as<T>();
      } catch (const YAML::Exception&) {
        fail(n, field, type_name<T>());
      }
    }
  }

 private:
  [[noreturn]] void fail(const YAML::Node& n, const std::string& field,
                         const std::string& expected) const;

  YAML::Node node_;
  std::string file_, prefix_;
  std::set<std::string> seen_;
};

class Dumper {
 public:
  explicit Dumper(YAML::Emitter& out) : out_(out) {}
  template <class T>
  void operator()(const char* key, T& value, const char* comment = "") {
    out_ << YAML::Key << key << YAML::Value;
    write(value);
    if (comment && *comment) out_ << YAML::Comment(comment);
  }
  template <class T>
  void write(T& value) {
    if constexpr (OptionsStruct<T>) {
      out_ << YAML::BeginMap;
      value.visit(*this);
      out_ << YAML::EndMap;
    } else if constexpr (IsSequence<T>::value) {
      out_ << YAML::Flow << YAML::BeginSeq;
      for (auto& v : value) write(v);
      out_ << YAML::EndSeq;
    } else if constexpr (std::is_floating_point_v<T>) {
      // The shortest text that reads back the same value: 0.1, not 0.10000000000000001.
      if (std::isfinite(value)) {
        char text[32];
        out_ << std::string(text, std::to_chars(text, text + sizeof text, value).ptr);
      } else {
        out_ << value;  // .inf / .nan, which YAML reads back
      }
    } else {
      out_ << value;
    }
  }

 private:
  YAML::Emitter& out_;
};

struct Checker {
  template <class T>
  void operator()(const char* key, T& value, const char* = "") {
    if constexpr (OptionsStruct<T>) {
      try {
        value.visit(*this);
        value.check();
      } catch (const Error& e) {
        throw Error("", std::string(key) + "." + e.field(), e.expected());
      }
    }
  }
};

}  // namespace detail

// Runs check() on the struct and on every nested options struct; field names in the error are
// dotted paths ("sgm.p1").
template <OptionsStruct T>
void check_options(T& options) {
  detail::Checker checker;
  options.visit(checker);
  options.check();
}

// Loads options from a YAML mapping; file names the source in errors. Keys not in the struct are
// errors. Fields absent from the node keep their current (default) values. Runs check_options.
template <OptionsStruct T>
void load_options(const YAML::Node& node, T& options, const std::string& file = "") {
  if (node.IsNull()) return check_options(options);
  detail::Loader loader(node, file, "");
  loader.read(node, "", options);
  try {
    check_options(options);
  } catch (const Error& e) {
    throw Error(file, e.field(), e.expected());
  }
}

// Reads a YAML file (errors name the file and line) and loads it into options.
YAML::Node load_yaml_file(const std::string& path);
template <OptionsStruct T>
void load_options_file(const std::string& path, T& options) {
  load_options(load_yaml_file(path), options, path);
}

// The effective options as YAML text, each field with its unit/range comment.
template <OptionsStruct T>
std::string dump_options(T& options) {
  YAML::Emitter out;
  detail::Dumper dumper(out);
  dumper.write(options);
  return out.c_str();
}

}  // namespace omni
