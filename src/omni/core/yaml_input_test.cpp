#include "omni/core/yaml_input.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/core/options.hpp"
#include "omni/core/testing.hpp"

namespace omni {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_yaml(text, "c.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(YamlInput, ParsesAnOrdinaryDocument) {
  const YAML::Node n = parse_yaml("a: 1\nb: [1, 2, &x {c: 3}]\nd: *x\n", "c.yaml");
  EXPECT_EQ(n["a"].as<int>(), 1);
  EXPECT_EQ(n["d"]["c"].as<int>(), 3);
  EXPECT_TRUE(parse_yaml("", "c.yaml").IsNull());
}

// Issue 14: a duplicate key was accepted silently.
TEST(YamlInput, DuplicateKeyIsAnErrorNamingLineAndKey) {
  const std::string e = error_of("a: 1\nb:\n  c: 2\n  c: 3\n");
  EXPECT_NE(e.find("c.yaml:4"), std::string::npos) << e;
  EXPECT_NE(e.find("'c' a second time"), std::string::npos) << e;
  EXPECT_EQ(error_of("a: {c: 1}\nb: {c: 2}\n"), "");  // the same key in two mappings is fine
}

// Issue 14: a second YAML document was ignored.
TEST(YamlInput, SecondDocumentIsAnError) {
  const std::string e = error_of("a: 1\n---\nb: 2\n");
  EXPECT_NE(e.find("c.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("a single YAML document"), std::string::npos) << e;
}

TEST(YamlInput, AliasBombIsAnError) {
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 10; ++i) {
    const std::string name = std::to_string(i), previous = std::to_string(i - 1);
    text.append("a").append(name).append(": &a").append(name).append(" [");
    for (int k = 0; k < 10; ++k) text.append(k ? ", *a" : "*a").append(previous);
    text.append("]\n");
  }
  const std::string e = error_of(text);
  EXPECT_NE(e.find("aliases expanded"), std::string::npos) << e;
}

TEST(YamlInput, DeepNestingIsAnError) {
  const std::string e = error_of("format_version: " + std::string(50'000, '[') + "1" +
                                 std::string(50'000, ']'));
  EXPECT_NE(e.find("nesting of at most"), std::string::npos) << e;
  std::string block;
  for (int i = 0; i < 100; ++i) block += std::string(std::size_t(i), ' ') + "k:\n";
  EXPECT_NE(error_of(block).find("nesting of at most"), std::string::npos);
}

// Issue 14: a 12M-item list took 36 s and 5.6 GB before it was rejected; the node count stops it
// while parsing (here 300,000 items).
TEST(YamlInput, LongListIsRejectedBeforeTheTreeIsBuilt) {
  std::string text = "angles_deg: [";
  for (int i = 0; i < 300'000; ++i) text += "0,";
  text += "0]\n";
  EXPECT_NE(error_of(text).find("YAML nodes"), std::string::npos);
}

TEST(YamlInput, SyntaxErrorNamesTheLine) {
  const std::string e = error_of("a: 1\nb: [1, 2\n");
  EXPECT_NE(e.find("c.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("valid YAML"), std::string::npos) << e;
}

struct SmallOptions {
  std::string name = "x";
  template <class V>
  void visit(V& v) {
    v("name", name);
  }
  void check() const { require(name.size() < 10, "name", "a short name"); }
};

// Issue 14: the 50 MB value of a rejected config was echoed in full to stderr.
TEST(YamlInput, RejectedValueIsTruncatedInTheMessage) {
  const auto dir = testing::fresh_temp_dir("yaml_input_big");
  {
    std::ofstream out(dir / "c.yaml");
    out << "name: [" << std::string(1'000'000, 'v') << "]\n";
  }
  SmallOptions o;
  try {
    load_options_file((dir / "c.yaml").string(), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_LT(std::string(e.what()).size(), 400u) << std::string(e.what()).substr(0, 400);
  }
  {
    std::ofstream out(dir / "c.yaml");
    out << "name: " << std::string(limits::kMaxConfigBytes, 'v') << "\n";
  }
  try {
    load_options_file((dir / "c.yaml").string(), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at most 4 MiB"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace omni
