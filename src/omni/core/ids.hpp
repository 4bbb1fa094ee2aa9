#pragma once
// Strongly typed integer ids, so an object id is never passed where a track id is meant.
#include <compare>
#include <cstdint>
#include <functional>

namespace omni {

template <class Tag>
struct Id {
  std::int64_t value = -1;  // -1: none
  constexpr Id() = default;
  constexpr explicit Id(std::int64_t v) : value(v) {}
  constexpr bool valid() const { return value >= 0; }
  constexpr auto operator<=>(const Id&) const = default;
};

using ObjectId = Id<struct ObjectTag>;  // a ground-truth object in a simulated sequence
using TrackId = Id<struct TrackTag>;    // a tracked obstacle
using FrameIndex = Id<struct FrameTag>; // a frame of a sequence

}  // namespace omni

template <class Tag>
struct std::hash<omni::Id<Tag>> {
  std::size_t operator()(const omni::Id<Tag>& id) const noexcept {
    return std::hash<std::int64_t>()(id.value);
  }
};
