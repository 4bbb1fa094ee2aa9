#include "omni/track/class_vote.hpp"

#include <algorithm>
#include <array>

#include "omni/track/tracker.hpp"

namespace omni {

void ClassVoteOptions::check() const {
  require(min_age >= 0 && min_age <= 1000, "min_age", "frames in [0, 1000]");
  require(window >= 1 && window <= 1000, "window", "an integer in [1, 1000]");
  require(history_out >= 0 && history_out <= 1000, "history_out", "an integer in [0, 1000]");
}

ObjectClass majority_class(std::span<const ObjectClass> history, int window) {
  constexpr int kClasses = int(ObjectClass::kStructure) + 1;
  std::array<int, kClasses> votes{};
  std::array<int, kClasses> last_seen{};  // position of the class's latest vote, + 1
  const std::size_t n = std::min(history.size(), std::size_t(std::max(window, 1)));
  const auto recent = history.last(n);
  for (std::size_t i = 0; i < recent.size(); ++i) {
    const int c = int(recent[i]);
    ++votes[c];
    last_seen[c] = int(i) + 1;
  }
  int best = int(history.back());
  for (int c = 0; c < kClasses; ++c)
    if (votes[c] > votes[best] || (votes[c] == votes[best] && last_seen[c] > last_seen[best]))
      best = c;
  return ObjectClass(best);
}

ObjectClass voted_class(std::span<const ObjectClass> history, int track_age,
                        const ClassVoteOptions& options) {
  if (!options.enabled || track_age <= options.min_age) return history.back();
  return majority_class(history, options.window);
}

void apply_class_vote(const Tracker& tracker, const ClassVoteOptions& options,
                      std::vector<Obstacle>& obstacles) {
  const std::vector<Track>& tracks = tracker.tracks();
  for (Obstacle& o : obstacles) {
    if (o.track_state.empty()) continue;
    // A few dozen tracks: a linear search needs no index to maintain.
    const auto t = std::find_if(tracks.begin(), tracks.end(),
                                [&](const Track& tr) { return tr.id == o.id; });
    if (t == tracks.end() || t->class_history.empty()) continue;
    const std::span<const ObjectClass> h(t->class_history);
    // A coasting track's class is that of its last detection, the history's last entry; a split
    // piece's is the whole detection's, its own cls (the tracker keeps it out of the history).
    o.frame_class = o.split ? o.cls : h.back();
    const std::size_t keep = std::min(h.size(), std::size_t(options.history_out));
    o.class_history.assign(h.end() - std::ptrdiff_t(keep), h.end());
    o.cls = voted_class(h, o.track_age, options);
  }
}

}  // namespace omni
