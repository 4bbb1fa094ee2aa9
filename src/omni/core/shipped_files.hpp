#pragma once
// Where the files shipped with omnistereo (models/, scenarios/, data/) are found at run time, so
// that a built or an installed program finds them from any working folder. The roots, in order:
//   1. <folder of the running executable>/../share/omnistereo: an installed binary, wherever the
//      install tree was put (`cmake --install build --prefix P` puts the files in
//      P/share/omnistereo and the binary in P/bin);
//   2. the source tree the library was built from (a build tree, and an installed library whose
//      source tree still exists);
//   3. <install prefix configured at build time>/share/omnistereo (a program of one's own linked
//      against a library installed at its configured prefix).
// The source tree comes before the configured prefix so that a build tree never picks up the
// files of an older install. Each root is a compile-time constant or read from /proc/self/exe;
// a root that does not exist is skipped.
#include <filesystem>
#include <vector>

namespace omni {

// The roots above that exist, in order.
std::vector<std::filesystem::path> shipped_roots();
// The first root/relative that exists (a file or a folder), or "" when no root holds it.
std::filesystem::path find_shipped(const std::filesystem::path& relative);

}  // namespace omni
