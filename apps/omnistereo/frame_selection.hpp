#pragma once
// `--frames` of the commands that read a sequence (run, stereo): one meaning everywhere.
//   N    the first N frames of the sequence (a count; 0 = all)
//   A:B  the frames whose frames.csv index lies in [A, B); "A:" from A on
// Anything else is bad usage (exit 2), with an error that names --frames.
#include <charconv>
#include <cstdint>
#include <regex>
#include <string>
#include <vector>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/io/sequence.hpp"

namespace omni::cli {

struct FrameSelection {
  std::int64_t count = 0;  // the first `count` frames, 0 = all (when not a range)
  bool range = false;      // an index range [first, last) instead of a count
  std::int64_t first = 0, last = INT64_MAX;
};

inline FrameSelection parse_frame_selection(const std::string& s) {
  FrameSelection f;
  if (s.empty()) return f;
  const auto bad = [&](const std::string& expected) {
    return UsageError(Error("", "--frames", expected, "'" + s + "'"));
  };
  // Digits that fit in int64 (std::from_chars reports overflow, std::stoll a bare out_of_range).
  const auto number = [&](const std::string& digits) {
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    if (ec != std::errc() || end != digits.data() + digits.size() || v == INT64_MAX)
      throw bad("numbers below 2^63 - 1 (N, A:B or A:)");
    return v;
  };
  std::smatch m;
  static const std::regex range(R"((\d*):(\d*))"), count(R"(\d+)");
  if (std::regex_match(s, m, range)) {
    f.range = true;
    f.first = m[1].length() ? number(m[1]) : 0;
    f.last = m[2].length() ? number(m[2]) : INT64_MAX;
    if (f.last <= f.first) throw bad("A:B with A < B");
    return f;
  }
  if (std::regex_match(s, count)) {
    f.count = number(s);
    return f;
  }
  throw bad("a frame count N or an index range A:B (B exclusive) or A:");
}

// The positions in `frames` (frames.csv order) that the selection takes.
inline std::vector<std::size_t> select_frames(const FrameSelection& f,
                                              const std::vector<FrameRecord>& frames) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (f.range ? (frames[i].index >= f.first && frames[i].index < f.last)
                : (f.count == 0 || std::int64_t(i) < f.count))
      out.push_back(i);
  }
  return out;
}

}  // namespace omni::cli
