#include "omni/core/options.hpp"

#include <gtest/gtest.h>

namespace omni {
namespace {

struct InnerOptions {
  double p1 = 8.0;  // cost units, > 0
  std::array<double, 2> radii{11.0, 4.0};
  template <class V>
  void visit(V& v) {
    v("p1", p1, "cost units, > 0");
    v("radii", radii, "m");
  }
  void check() const { require(p1 > 0, "p1", "a positive number"); }
};

struct OuterOptions {
  int max_disparity = 128;
  bool enabled = true;
  std::string name = "sgm";
  std::vector<double> angles_deg{-50, 0, 50};
  InnerOptions inner;
  template <class V>
  void visit(V& v) {
    v("max_disparity", max_disparity, "px, multiple of 16");
    v("enabled", enabled);
    v("name", name);
    v("angles_deg", angles_deg);
    v("inner", inner);
  }
  void check() const {
    require(max_disparity > 0 && max_disparity % 16 == 0, "max_disparity", "a multiple of 16");
  }
};

TEST(Options, LoadsOverridesAndKeepsDefaults) {
  OuterOptions o;
  load_options(YAML::Load("max_disparity: 64\ninner: {p1: 3.5}\nangles_deg: [1, 2]"), o, "x.yaml");
  EXPECT_EQ(o.max_disparity, 64);
  EXPECT_DOUBLE_EQ(o.inner.p1, 3.5);
  EXPECT_DOUBLE_EQ(o.inner.radii[0], 11.0);
  EXPECT_EQ(o.angles_deg, (std::vector<double>{1, 2}));
  EXPECT_EQ(o.name, "sgm");
}

std::string error_of(const std::string& yaml) {
  OuterOptions o;
  try {
    load_options(YAML::Load(yaml), o, "cfg.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Options, UnknownKeyIsAnErrorNamingFileLineAndKey) {
  const std::string e = error_of("max_disparity: 64\ninner:\n  p2: 3");
  EXPECT_NE(e.find("cfg.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("inner.p2"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown"), std::string::npos) << e;
}

TEST(Options, WrongTypeAndRangeAreErrors) {
  EXPECT_NE(error_of("max_disparity: many").find("'max_disparity': expected an integer"),
            std::string::npos);
  EXPECT_NE(error_of("inner: {radii: [1, 2, 3]}").find("a list of 2 values"), std::string::npos);
  EXPECT_NE(error_of("max_disparity: 65").find("a multiple of 16"), std::string::npos);
  EXPECT_NE(error_of("inner: {p1: -1}").find("inner.p1"), std::string::npos);
  EXPECT_NE(error_of("inner: 3").find("a mapping"), std::string::npos);
}

TEST(Options, DumpLoadsBackToTheSameValues) {
  OuterOptions a;
  a.max_disparity = 256;
  a.inner.p1 = 2.25;
  a.angles_deg = {7};
  OuterOptions b;
  load_options(YAML::Load(dump_options(a)), b);
  EXPECT_EQ(b.max_disparity, 256);
  EXPECT_DOUBLE_EQ(b.inner.p1, 2.25);
  EXPECT_EQ(b.angles_deg, a.angles_deg);
}

TEST(Options, DumpWritesTheShortestExactNumbers) {
  OuterOptions a;
  a.inner.p1 = 0.1;
  a.inner.radii = {1.0 / 3.0, 4.0};
  const std::string text = dump_options(a);
  EXPECT_NE(text.find("p1: 0.1"), std::string::npos) << text;
  EXPECT_EQ(text.find("0.10000"), std::string::npos) << text;
  OuterOptions b;
  load_options(YAML::Load(text), b);
  EXPECT_EQ(b.inner.p1, 0.1);  // exactly: the text round-trips
  EXPECT_EQ(b.inner.radii[0], 1.0 / 3.0);
}

}  // namespace
}  // namespace omni
