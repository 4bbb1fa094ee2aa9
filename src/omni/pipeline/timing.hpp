#pragma once
// Per-stage timing of a run: every stage of every frame is timed, and timing.json reports each
// stage's median, p95 and max milliseconds and the whole pipeline's frames per second.
#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "omni/io/results.hpp"

namespace omni {

class StageTimer {
 public:
  // Adds one sample of a stage (ms).
  void add(const std::string& stage, double ms) { samples_[stage].push_back(ms); }
  // Counts a processed frame and the wall time it took end to end (ms).
  void add_frame(double total_ms);
  RunTiming summary() const;
  const std::vector<double>& samples(const std::string& stage) const { return samples_.at(stage); }

 private:
  std::map<std::string, std::vector<double>> samples_;
  std::int64_t frames_ = 0;
  double total_ms_ = 0;
};

// Times a scope: ms() since construction.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }
  void restart() { start_ = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Percentile p in [0, 100] of unsorted samples (nearest rank); 0 for none.
double percentile(std::vector<double> samples, double p);

}  // namespace omni
