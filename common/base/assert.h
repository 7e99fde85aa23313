#pragma once

// Two kinds of checks, kept apart as Drake does:
//
//  VSGRASP_DEMAND(cond)       a developer's promise. If it fails, vsgrasp has a
//                             bug: print where and abort. Never used for input a
//                             user, a file or a message can get wrong.
//  VSGRASP_THROW_UNLESS(cond) a check of user input (arguments, files, CLI
//                             values). Throws std::invalid_argument naming the
//                             condition, so callers can report it and go on.
//
// Per-cycle functions (kinematics, control law) do not throw; they return a
// status code instead, so a bad pose never becomes an exception in a 100 Hz loop.

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace vsgrasp {
namespace internal {

[[noreturn]] inline void DemandFailed(const char* cond, const char* file, int line) {
  std::fprintf(stderr, "vsgrasp: internal error: condition '%s' failed at %s:%d\n", cond, file,
               line);
  std::abort();
}

[[noreturn]] inline void ThrowUnlessFailed(const char* cond, const char* func) {
  throw std::invalid_argument(std::string(func) + ": condition '" + cond + "' is not met");
}

}  // namespace internal
}  // namespace vsgrasp

#define VSGRASP_DEMAND(cond)                                                   \
  do {                                                                         \
    if (!(cond)) ::vsgrasp::internal::DemandFailed(#cond, __FILE__, __LINE__); \
  } while (0)

#define VSGRASP_THROW_UNLESS(cond)                                        \
  do {                                                                    \
    if (!(cond)) ::vsgrasp::internal::ThrowUnlessFailed(#cond, __func__); \
  } while (0)
