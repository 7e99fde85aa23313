#pragma once

// Runs a command-line tool from bin/ in a test and captures what it printed.

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace vsgrasp::test {

struct CommandResult {
  int exit_code = -1;
  std::string out;  // standard output
  std::string err;  // standard error
};

/// Runs `VSGRASP_BIN_DIR/<tool> <args>` through /bin/sh (args are passed as
/// written, so quote them for the shell). Standard input is /dev/null unless
/// `stdin_text` is given.
inline CommandResult RunTool(const std::string& tool, const std::string& args,
                             const std::string& stdin_text = "") {
  char err_path[] = "/tmp/vsgrasp_test_stderr_XXXXXX";
  const int err_fd = mkstemp(err_path);
  if (err_fd < 0) throw std::runtime_error("mkstemp failed");
  close(err_fd);
  char in_path[] = "/tmp/vsgrasp_test_stdin_XXXXXX";
  const int in_fd = mkstemp(in_path);
  if (in_fd < 0) throw std::runtime_error("mkstemp failed");
  if (!stdin_text.empty() && write(in_fd, stdin_text.data(), stdin_text.size()) !=
                                 static_cast<ssize_t>(stdin_text.size())) {
    throw std::runtime_error("write failed");
  }
  close(in_fd);
  const std::string command =
      std::string(VSGRASP_BIN_DIR) + "/" + tool + " " + args + " <" + in_path + " 2>" + err_path;
  CommandResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("popen failed: " + command);
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (FILE* f = fopen(err_path, "r")) {
    while ((n = fread(buffer.data(), 1, buffer.size(), f)) > 0) result.err.append(buffer.data(), n);
    fclose(f);
  }
  unlink(err_path);
  unlink(in_path);
  return result;
}

/// The last non-empty line of a program's output (without its newline): where
/// the tools print their one-line JSON verdict or summary.
inline std::string LastLine(const std::string& out) {
  std::string s = out;
  while (!s.empty() && s.back() == '\n') s.pop_back();
  const size_t nl = s.rfind('\n');
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

}  // namespace vsgrasp::test
