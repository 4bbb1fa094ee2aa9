#include "omni/core/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace omni {
namespace {
int g_override = -1;  // -1: follow isatty, 0: off, 1: on
}

void Progress::set_terminal_override(int on_off_default) { g_override = on_off_default; }

Progress::Progress(std::string label, std::size_t total, bool quiet)
    : label_(std::move(label)),
      total_(total),
      enabled_(!quiet && (g_override >= 0 ? g_override == 1 : isatty(STDERR_FILENO) == 1)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { finish(); }

void Progress::step(std::size_t n) {
  done_ += n;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ > std::chrono::milliseconds(100) || (total_ && done_ >= total_)) {
    last_draw_ = now;
    draw(false);
  }
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (enabled_) draw(true);
}

void Progress::draw(bool final) {
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = s > 0 ? done_ / s : 0.0;
  constexpr int kWidth = 30;
  char bar[kWidth + 1] = {};
  const double frac = total_ ? std::min(1.0, double(done_) / total_) : 0.0;
  for (int i = 0; i < kWidth; ++i) bar[i] = i < frac * kWidth ? '#' : '.';
  if (total_) {
    const double eta = rate > 0 ? (total_ - std::min(done_, total_)) / rate : 0.0;
    std::fprintf(stderr, "\r%s [%s] %zu/%zu  %.1f/s  ETA %.0fs ", label_.c_str(), bar, done_,
                 total_, rate, eta);
  } else {
    std::fprintf(stderr, "\r%s %zu  %.1f/s ", label_.c_str(), done_, rate);
  }
  if (final) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace omni
