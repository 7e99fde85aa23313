#include "common/io/install_layout.h"

#include <limits.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#ifndef VSGRASP_SOURCE_DIR
#error "VSGRASP_SOURCE_DIR must name the source tree (common/io/CMakeLists.txt)"
#endif

namespace vsgrasp::io {

std::string ExecutablePath(const std::string& fallback) {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return fallback;
  buf[n] = '\0';
  return buf;
}

std::string ExecutableDir() {
  const std::string path = ExecutablePath("");
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string DataDir() {
  const char* env = std::getenv("VSGRASP_DATA_DIR");
  if (env != nullptr && env[0] != '\0') return env;
  std::error_code ec;
  const std::filesystem::path installed =
      std::filesystem::path(ExecutableDir()) / ".." / "share" / "vsgrasp";
  if (std::filesystem::is_directory(installed, ec)) {
    return installed.lexically_normal().string();
  }
  return VSGRASP_SOURCE_DIR;
}

std::string DataPath(const std::string& relative) { return DataDir() + "/" + relative; }

}  // namespace vsgrasp::io
