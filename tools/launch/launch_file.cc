#include "tools/launch/launch_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <set>
#include <sstream>
#include <stdexcept>

namespace vsgrasp::launch {

namespace {

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

// A '#' starts a comment unless it is inside quotes.
std::string StripComment(const std::string& line) {
  char quote = 0;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote != 0) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#') {
      return line.substr(0, i);
    }
  }
  return line;
}

bool IsExecutableFile(const std::string& path) {
  struct stat st {};
  // access(X_OK) alone is true for root on any file with an x bit for anyone;
  // require one explicitly so a data file is never taken for a program.
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && (st.st_mode & 0111) != 0 &&
         access(path.c_str(), X_OK) == 0;
}

bool ValidName(const std::string& name) {
  if (name.empty()) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

class Parser {
 public:
  Parser(std::string filename, const std::map<std::string, std::string>& variables)
      : filename_(std::move(filename)), variables_(variables) {}

  [[noreturn]] void Fail(int line, const std::string& reason) const {
    throw LaunchFileError(filename_ + ":" + std::to_string(line) + ": " + reason);
  }

  std::string Substitute(const std::string& value, int line) const {
    std::string out;
    for (size_t i = 0; i < value.size(); ++i) {
      if (value[i] == '$' && i + 1 < value.size() && value[i + 1] == '{') {
        const size_t close = value.find('}', i + 2);
        if (close == std::string::npos) Fail(line, "unterminated ${ in '" + value + "'");
        const std::string var = value.substr(i + 2, close - i - 2);
        const auto it = variables_.find(var);
        if (it == variables_.end()) Fail(line, "unknown variable ${" + var + "}");
        out += it->second;
        i = close;
      } else {
        out += value[i];
      }
    }
    return out;
  }

  bool ParseBool(const std::string& value, int line, const std::string& key) const {
    if (value == "true" || value == "yes" || value == "1") return true;
    if (value == "false" || value == "no" || value == "0") return false;
    Fail(line, key + ": expected true or false, got '" + value + "'");
  }

  double ParseNonNegative(const std::string& value, int line, const std::string& key) const {
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || errno != 0 || !(x >= 0) || x > 1e6) {
      Fail(line, key + ": expected a number >= 0, got '" + value + "'");
    }
    return x;
  }

 private:
  std::string filename_;
  const std::map<std::string, std::string>& variables_;
};

}  // namespace

std::vector<std::string> SplitCommand(const std::string& command) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (size_t i = 0; i < command.size(); ++i) {
    const char c = command[i];
    if (quote != 0) {
      if (c == quote) {
        quote = 0;
      } else if (c == '\\' && quote == '"' && i + 1 < command.size()) {
        word += command[++i];
      } else {
        word += c;
      }
    } else if (c == '"' || c == '\'') {
      quote = c;
      in_word = true;
    } else if (c == '\\' && i + 1 < command.size()) {
      word += command[++i];
      in_word = true;
    } else if (c == ' ' || c == '\t') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (quote != 0) throw std::invalid_argument("unterminated quote");
  if (in_word) words.push_back(word);
  return words;
}

std::optional<std::string> ResolveProgram(const std::string& program,
                                          const std::vector<std::string>& search_dirs) {
  if (program.find('/') != std::string::npos) {
    return IsExecutableFile(program) ? std::optional<std::string>(program) : std::nullopt;
  }
  std::vector<std::string> dirs = search_dirs;
  if (const char* path = std::getenv("PATH")) {
    std::stringstream ss(path);
    std::string dir;
    while (std::getline(ss, dir, ':')) {
      if (!dir.empty()) dirs.push_back(dir);
    }
  }
  for (const auto& dir : dirs) {
    const std::string candidate = dir + "/" + program;
    if (IsExecutableFile(candidate)) return candidate;
  }
  return std::nullopt;
}

LaunchSpec ParseLaunchFile(
    const std::string& text, const std::string& filename,
    const std::map<std::string, std::string>& variables,
    const std::function<std::optional<std::string>(const std::string&)>& resolve) {
  Parser p(filename, variables);
  LaunchSpec spec;
  std::vector<ProcessSpec> processes;
  std::map<std::string, int> after_line;  // "name" -> line of its after = ...
  std::map<std::string, int> command_line;
  std::set<std::string> seen_keys;

  enum class Section { kNone, kLaunch, kProcess } section = Section::kNone;
  bool seen_launch = false;

  std::stringstream ss(text);
  std::string raw;
  int line_no = 0;
  while (std::getline(ss, raw)) {
    ++line_no;
    const std::string line = Trim(StripComment(raw));
    if (line.empty()) continue;

    if (line.front() == '[') {
      if (line.back() != ']') p.Fail(line_no, "a section header must end with ']'");
      const std::string header = Trim(line.substr(1, line.size() - 2));
      seen_keys.clear();
      if (header == "launch") {
        if (seen_launch) p.Fail(line_no, "a second [launch] section");
        seen_launch = true;
        section = Section::kLaunch;
      } else if (header.rfind("process", 0) == 0) {
        const std::string name = Trim(header.substr(7));
        if (!ValidName(name)) {
          p.Fail(line_no,
                 "[process NAME]: NAME must be letters, digits, '_' or '-', got '" + name + "'");
        }
        for (const auto& other : processes) {
          if (other.name == name) {
            p.Fail(line_no, "process '" + name + "' is defined twice (first at line " +
                                std::to_string(other.line) + ")");
          }
        }
        ProcessSpec proc;
        proc.name = name;
        proc.line = line_no;
        proc.heartbeat = name;
        std::transform(proc.heartbeat.begin(), proc.heartbeat.end(), proc.heartbeat.begin(),
                       [](unsigned char c) { return c == '-' ? '_' : std::toupper(c); });
        processes.push_back(proc);
        section = Section::kProcess;
      } else {
        p.Fail(line_no, "unknown section [" + header + "] (expected [launch] or [process NAME])");
      }
      continue;
    }

    const auto eq = line.find('=');
    if (eq == std::string::npos) p.Fail(line_no, "expected 'key = value', got '" + line + "'");
    const std::string key = Trim(line.substr(0, eq));
    const std::string value = Trim(line.substr(eq + 1));
    if (section == Section::kNone) p.Fail(line_no, "'" + key + "' outside any section");
    if (!seen_keys.insert(key).second) p.Fail(line_no, "key '" + key + "' given twice");

    if (section == Section::kLaunch) {
      if (key == "run_dir") {
        if (value.empty()) p.Fail(line_no, "run_dir: empty");
        spec.run_dir = p.Substitute(value, line_no);
      } else if (key == "record") {
        spec.record = p.ParseBool(value, line_no, key);
      } else if (key == "record_exclude") {
        if (value.empty())
          p.Fail(line_no, "record_exclude: empty (leave it out to record everything)");
        spec.record_exclude = value;
      } else if (key == "status_interval_s") {
        spec.status_interval_s = p.ParseNonNegative(value, line_no, key);
      } else {
        p.Fail(line_no, "unknown key '" + key +
                            "' in [launch] (known: run_dir, record, record_exclude, "
                            "status_interval_s)");
      }
      continue;
    }

    ProcessSpec& proc = processes.back();
    if (key == "command") {
      std::vector<std::string> words;
      try {
        words = SplitCommand(p.Substitute(value, line_no));
      } catch (const std::invalid_argument& e) {
        p.Fail(line_no, std::string("command: ") + e.what());
      }
      if (words.empty()) p.Fail(line_no, "command: empty");
      const auto resolved = resolve(words[0]);
      if (!resolved) {
        p.Fail(line_no, "command: program '" + words[0] +
                            "' not found (looked in the launcher's bin/ and $PATH)");
      }
      words[0] = *resolved;
      proc.argv = words;
      command_line[proc.name] = line_no;
    } else if (key == "heartbeat") {
      if (value == "none") {
        proc.heartbeat.clear();
      } else if (ValidName(value)) {
        proc.heartbeat = value;
      } else {
        p.Fail(line_no, "heartbeat: expected a process name or 'none', got '" + value + "'");
      }
    } else if (key == "after") {
      std::string list = value;
      std::replace(list.begin(), list.end(), ',', ' ');
      std::stringstream names(list);
      std::string name;
      while (names >> name) proc.after.push_back(name);
      after_line[proc.name] = line_no;
    } else if (key == "respawn") {
      if (value == "never") {
        proc.respawn = Respawn::kNever;
      } else if (value == "on-failure") {
        proc.respawn = Respawn::kOnFailure;
      } else if (value == "always") {
        proc.respawn = Respawn::kAlways;
      } else {
        p.Fail(line_no, "respawn: expected never, on-failure or always, got '" + value + "'");
      }
    } else if (key == "max_restarts") {
      const double n = p.ParseNonNegative(value, line_no, key);
      if (n != static_cast<int>(n)) p.Fail(line_no, "max_restarts: expected a whole number");
      proc.max_restarts = static_cast<int>(n);
    } else if (key == "startup_timeout_s") {
      proc.startup_timeout_s = p.ParseNonNegative(value, line_no, key);
      if (proc.startup_timeout_s == 0) p.Fail(line_no, "startup_timeout_s: must be > 0");
    } else if (key == "exit_with") {
      proc.exit_with = p.ParseBool(value, line_no, key);
    } else {
      p.Fail(line_no, "unknown key '" + key + "' in [process " + proc.name +
                          "] (known: command, heartbeat, after, respawn, max_restarts, "
                          "startup_timeout_s, exit_with)");
    }
  }

  if (processes.empty()) p.Fail(line_no, "no [process NAME] section");
  std::map<std::string, const ProcessSpec*> by_name;
  for (const auto& proc : processes) by_name[proc.name] = &proc;
  for (const auto& proc : processes) {
    if (proc.argv.empty()) p.Fail(proc.line, "process '" + proc.name + "' has no command");
    for (const auto& dep : proc.after) {
      if (dep == proc.name) p.Fail(after_line[proc.name], "process '" + dep + "' is after itself");
      if (by_name.count(dep) == 0) {
        p.Fail(after_line[proc.name], "after: unknown process '" + dep + "'");
      }
    }
  }

  // Start order: a depth-first topological sort in file order, which also finds
  // a cycle and names it.
  enum Mark { kNew, kActive, kDone };
  std::map<std::string, Mark> mark;
  std::vector<std::string> stack;
  std::function<void(const ProcessSpec&)> visit = [&](const ProcessSpec& proc) {
    if (mark[proc.name] == kDone) return;
    if (mark[proc.name] == kActive) {
      std::string cycle;
      const auto from = std::find(stack.begin(), stack.end(), proc.name);
      for (auto it = from; it != stack.end(); ++it) cycle += *it + " -> ";
      cycle += proc.name;
      p.Fail(after_line[proc.name], "dependency cycle: " + cycle);
    }
    mark[proc.name] = kActive;
    stack.push_back(proc.name);
    for (const auto& dep : proc.after) visit(*by_name[dep]);
    stack.pop_back();
    mark[proc.name] = kDone;
    spec.processes.push_back(proc);
  };
  for (const auto& proc : processes) visit(proc);
  return spec;
}

}  // namespace vsgrasp::launch
