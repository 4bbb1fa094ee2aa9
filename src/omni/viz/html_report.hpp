#pragma once
// One self-contained HTML page about a run (`omnistereo report`): the evaluation's tables, plots
// of the stage times and of recall by distance and by class, a strip of overlay frames and the
// video, every picture and the video embedded as data: URIs, so the page is one file that opens
// anywhere. A small script on the page checks, once loaded, that every image decoded and writes
// the count into <body data-images="ok N/N"> (or "failed K/N"), for a headless browser to read.
#include <optional>
#include <string>
#include <vector>

#include "omni/eval/detection.hpp"
#include "omni/io/results.hpp"

namespace omni {

struct HtmlReportInput {
  std::string title;                          // the run, e.g. its folder
  std::vector<std::string> facts;             // "frames: 200", "frames/s: 32.6", ...
  std::optional<RunTiming> timing;            // timing.json
  std::optional<EvalReport> detection;        // with ground truth
  std::string tables;                         // the evaluation's text tables, shown as they print
  std::vector<std::string> strip_jpegs;       // encoded JPEG bytes of overlay frames
  std::vector<std::string> strip_captions;    // one a frame
  std::string video_mp4;                      // encoded MP4 bytes, or empty
  std::string video_note;                     // why there is no video, or where it is
};

// Base64 (RFC 4648, with padding) of bytes.
std::string base64(const std::string& bytes);

std::string html_report(const HtmlReportInput& in);

}  // namespace omni
