#include "omni/core/shipped_files.hpp"

#include <system_error>

// Compile-time roots (src/omni/core/CMakeLists.txt); empty when built without them.
#ifndef OMNI_SOURCE_ROOT
#define OMNI_SOURCE_ROOT ""
#endif
#ifndef OMNI_INSTALL_SHARE_ROOT
#define OMNI_INSTALL_SHARE_ROOT ""
#endif

namespace omni {

namespace fs = std::filesystem;

std::vector<fs::path> shipped_roots() {
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && exe.has_parent_path())
    candidates.push_back(exe.parent_path().parent_path() / "share" / "omnistereo");
  candidates.emplace_back(OMNI_SOURCE_ROOT);
  candidates.emplace_back(OMNI_INSTALL_SHARE_ROOT);
  std::vector<fs::path> roots;
  for (const fs::path& c : candidates) {
    if (c.empty() || !fs::is_directory(c, ec)) continue;
    bool seen = false;
    for (const fs::path& r : roots) seen = seen || fs::equivalent(r, c, ec);
    if (!seen) roots.push_back(c);
  }
  return roots;
}

fs::path find_shipped(const fs::path& relative) {
  std::error_code ec;
  for (const fs::path& root : shipped_roots()) {
    const fs::path p = root / relative;
    if (fs::exists(p, ec)) return p;
  }
  return {};
}

}  // namespace omni
