#pragma once
// A progress bar on stderr: drawn only when stderr is a terminal and not quiet, so logs and CI
// output stay clean.
#include <chrono>
#include <cstddef>
#include <string>

namespace omni {

class Progress {
 public:
  // total: number of steps (0 = unknown); quiet: never draw.
  Progress(std::string label, std::size_t total, bool quiet = false);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void step(std::size_t n = 1);
  // Draws the final state and a newline (idempotent; the destructor calls it).
  void finish();
  bool enabled() const { return enabled_; }
  std::size_t done() const { return done_; }

  // Forces drawing on or off (tests; the default follows isatty(stderr)).
  static void set_terminal_override(int on_off_default);

 private:
  void draw(bool final);

  std::string label_;
  std::size_t total_, done_ = 0;
  bool enabled_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace omni
