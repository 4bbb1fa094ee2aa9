#include "omni/pipeline/timing.hpp"

#include <algorithm>
#include <cmath>

namespace omni {

double percentile(std::vector<double> s, double p) {
  if (s.empty()) return 0.0;
  std::sort(s.begin(), s.end());
  const std::size_t rank = std::size_t(std::ceil(p / 100.0 * s.size()));
  return s[std::clamp<std::size_t>(rank, 1, s.size()) - 1];
}

void StageTimer::add_frame(double total_ms) {
  ++frames_;
  total_ms_ += total_ms;
  add("total", total_ms);
}

RunTiming StageTimer::summary() const {
  RunTiming t;
  t.frames = frames_;
  t.fps = total_ms_ > 0 ? frames_ * 1000.0 / total_ms_ : 0.0;
  for (const auto& [stage, s] : samples_)
    t.stages[stage] = {percentile(s, 50), percentile(s, 95), percentile(s, 100)};
  return t;
}

}  // namespace omni
