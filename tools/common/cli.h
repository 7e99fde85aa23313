#pragma once

// Helpers shared by the command-line tools: strict parsing of numbers and poses,
// and the JSON shape of a pose. Every user-input error throws CliError with a
// one-line message; a tool's main() catches it, prints it and exits 2.

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "controller/math/rotation.h"

namespace vsgrasp::cli {

/// A user-input error: bad number, bad JSON, wrong argument count.
class CliError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses a finite double from the whole of `text` ("1e-3", "-2.5"). Throws
/// CliError naming `what` for empty text, trailing characters, NaN or infinity.
double ParseFiniteDouble(const std::string& text, const std::string& what);

/// Reads a finite number from a JSON value; throws CliError naming `what`.
double FiniteNumberFromJson(const nlohmann::json& value, const std::string& what);

/// Pose JSON: {"T": [[4 rows of 4]], "rpy": [r, p, y], "p": [x, y, z]}; rad, cm;
/// rpy in METHOD §2's convention.
nlohmann::json TransformToJson(const Transform& T);

/// Reads {"rpy": [..3], "p": [..3]} or {"T": [[4x4]]}. A given T must be rigid:
/// its rotation block orthonormal with det +1 (to 1e-6) and last row 0 0 0 1.
/// Throws CliError naming `what` and the problem.
Transform TransformFromJson(const nlohmann::json& value, const std::string& what);

/// Runs body(); on CliError or nlohmann::json::exception prints
/// "<tool>: error: <message>" on one line to stderr and returns 2. Other
/// exceptions print the same way and return 3 (a bug, but never a crash).
int RunCli(const char* tool, int (*body)(int, char**), int argc, char** argv);

}  // namespace vsgrasp::cli
