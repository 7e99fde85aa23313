#pragma once

// Where a vsgrasp program finds its fellow programs and its data, the same way
// in the build tree and in an installed tree (`cmake --install`, the .deb, or
// a `dpkg -x` scratch root), so that no program reads the source tree once it
// is installed.
//
// Installed layout (FHS; see docs/install.md):
//   <prefix>/bin/vsgrasp-*             the programs
//   <prefix>/share/vsgrasp/            the data, at the same relative paths as in
//                                      the source tree: config/, simulator/models/,
//                                      simulator/scenarios/, tools/*/*.py, lcmtypes/
// A program at <dir>/vsgrasp-x uses <dir>/../share/vsgrasp when that folder
// exists (the tree is relocatable: nothing depends on the prefix it was built
// for); otherwise it is a program of the build tree and uses the source tree it
// was built from. VSGRASP_DATA_DIR, when set, overrides both.

#include <string>

namespace vsgrasp::io {

/// The folder of the running program (from /proc/self/exe), without a
/// trailing '/'; "." when the kernel cannot say (no /proc).
std::string ExecutableDir();

/// The full path of the running program; `fallback` when the kernel cannot say.
std::string ExecutablePath(const std::string& fallback);

/// The root of vsgrasp's data: $VSGRASP_DATA_DIR, else
/// ExecutableDir()/../share/vsgrasp when it exists, else the source tree.
std::string DataDir();

/// DataDir() + "/" + `relative`, for a path relative to the source tree's root
/// ("config", "simulator/models/home.xml"). The file need not exist.
std::string DataPath(const std::string& relative);

}  // namespace vsgrasp::io
