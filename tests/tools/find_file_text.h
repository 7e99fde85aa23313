#pragma once

// The text of the last file named `name` found under `dir` (recursively), or ""
// when none is: for tests that look into a run folder whose name they do not know
// (vsgrasp-episode's run folders carry a time stamp and a pid).

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vsgrasp::test {

inline std::string FindFileText(const std::filesystem::path& dir, const std::string& name) {
  std::string text;
  std::error_code ec;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir, ec)) {
    if (entry.path().filename() != name) continue;
    std::ifstream in(entry.path());
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  return text;
}

}  // namespace vsgrasp::test
