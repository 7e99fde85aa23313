#pragma once

// Helpers shared by the command-line tools: strict parsing of numbers and poses,
// and the JSON shape of a pose. Every user-input error throws CliError with a
// one-line message; a tool's main() catches it, prints it and exits 2.

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "common/math/rotation.h"

namespace vsgrasp::cli {

/// A user-input error: bad number, bad JSON, wrong argument count.
class CliError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses a finite double from the whole of `text` ("1e-3", "-2.5"). Throws
/// CliError naming `what` for empty text, trailing characters, NaN or infinity.
double ParseFiniteDouble(const std::string& text, const std::string& what);

/// Parses --rt-priority P: a whole number in [0, 99] (0: normal scheduling).
/// Throws CliError otherwise.
int ParseRtPriority(const std::string& text);

/// Reads a finite number from a JSON value; throws CliError naming `what`.
double FiniteNumberFromJson(const nlohmann::json& value, const std::string& what);

/// Pose JSON: {"T": [[4 rows of 4]], "rpy": [r, p, y], "p": [x, y, z]}; rad, cm;
/// rpy in docs/method.md §2's convention.
nlohmann::json TransformToJson(const Transform& T);

/// Reads {"rpy": [..3], "p": [..3]} or {"T": [[4x4]]}. A given T must be rigid:
/// its rotation block orthonormal with det +1 (to 1e-6) and last row 0 0 0 1.
/// Throws CliError naming `what` and the problem.
Transform TransformFromJson(const nlohmann::json& value, const std::string& what);

/// The option loop the tools share, so each states only its options:
///
///   for (cli::ArgReader args(argc, argv); args.Next();) {
///     const std::string& a = args.arg();
///     if (a == "--seed") o.seed = cli::ParseFiniteDouble(args.Value(), a);
///     else if (a == "--sync") while (args.HasValue()) o.sync.push_back(args.Value());
///     else throw cli::CliError("unknown argument '" + a + "'");
///   }
///
/// It borrows argv (which outlives it) and copies nothing else.
class ArgReader {
 public:
  ArgReader(int argc, char** argv) : argc_(argc), argv_(argv) {}

  /// Moves to the next argument; false when none is left.
  bool Next() {
    if (++index_ >= argc_) return false;
    arg_ = argv_[index_];
    return true;
  }
  /// The current argument (an option name or a positional argument).
  const std::string& arg() const { return arg_; }
  /// Consumes and returns the argument after the current option. Throws
  /// CliError "<option> needs a value" at the end of the command line.
  std::string Value() {
    if (index_ + 1 >= argc_) throw CliError(arg_ + " needs a value");
    return argv_[++index_];
  }
  /// True when an argument follows that is not an option (does not start with
  /// '-'): for options that take a list, such as --sync NAME...
  bool HasValue() const { return index_ + 1 < argc_ && argv_[index_ + 1][0] != '-'; }

 private:
  int argc_;
  char** argv_;
  int index_ = 0;  // argv[0] is the program
  std::string arg_;
};

/// Runs body(); on CliError or nlohmann::json::exception prints
/// "<tool>: error: <message>" on one line to stderr and returns 2. Other
/// exceptions print the same way and return 3 (a bug, but never a crash).
int RunCli(const char* tool, int (*body)(int, char**), int argc, char** argv);

}  // namespace vsgrasp::cli
