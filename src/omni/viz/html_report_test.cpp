#include "omni/viz/html_report.hpp"

#include <gtest/gtest.h>

namespace omni {
namespace {

TEST(HtmlReport, Base64MatchesRfc4648) {
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64(std::string("\xff\x00\x80", 3)), "/wCA");
}

TEST(HtmlReport, OnePageWithEverySectionEmbedded) {
  HtmlReportInput in;
  in.title = "run <1>";
  in.facts = {"frames: 2"};
  RunTiming t;
  t.frames = 2;
  t.fps = 30;
  t.stages["match"] = {12, 14, 15};
  t.stages["total"] = {30, 33, 35};
  in.timing = t;
  in.tables = "DEM | 1 < 2";
  in.strip_jpegs = {"\xff\xd8 not really a jpeg"};
  in.strip_captions = {"frame 000001"};
  in.video_note = "No overlay.mp4";
  const std::string h = html_report(in);
  EXPECT_EQ(h.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(h.find("run &lt;1&gt;"), std::string::npos);  // escaped, not markup
  EXPECT_NE(h.find("DEM | 1 &lt; 2"), std::string::npos);
  EXPECT_NE(h.find("data:image/png;base64,"), std::string::npos);  // the timing plot, embedded
  EXPECT_NE(h.find("data:image/jpeg;base64,"), std::string::npos);
  EXPECT_NE(h.find("Whole frame: median 30.0 ms"), std::string::npos);
  EXPECT_NE(h.find("data-images"), std::string::npos);
  EXPECT_EQ(h.find("src=\"file:"), std::string::npos);  // nothing outside the page
  EXPECT_EQ(h.find("<h2>Recall by distance"), std::string::npos);  // no evaluation given
}

}  // namespace
}  // namespace omni
