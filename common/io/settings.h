#pragma once

// Settings files: a process's tuning knobs read from YAML or JSON, checked key
// by key, and written back out as YAML with every key documented.
//
// A settings struct stays a plain struct of plain fields (as AprilTag exposes
// its knobs); beside it, a SettingsTable<T> names each field once, with its
// unit, its valid range and one line of documentation:
//
//   SettingsTable<LiftConfig> LiftTable() {
//     SettingsTable<LiftConfig> t;
//     t.Number("lift_cm", &LiftConfig::lift_cm, {0, 30}, "cm", "raise the grasp centre by");
//     t.Number("hold_s", &LiftConfig::hold_s, {0, 10}, "s", "then hold still for");
//     return t;
//   }
//
// Reading starts from the struct as it is (the built-in defaults, or a file read
// before) and changes only the keys the file gives, so a file may hold just
// what differs. An unknown key, a value of the wrong type or out of range, is a
// SettingsError whose message names the file and the key path
// ("paper.yaml: look.plane_from_view: expected true or false, got 'maybe'").
// Writing gives every key, so the effective settings of a run can be kept
// beside its log and read back bit for bit (numbers are printed with 17
// significant digits).
//
// The tree in between is Tree: JSON files are parsed by nlohmann
// (comments allowed), YAML files by yaml-cpp (a well-kept parser; YAML's
// grammar is not worth writing by hand) and converted. Not for per-cycle use:
// everything here allocates and throws.

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace vsgrasp::settings {

/// The tree of a settings file: JSON's data model, keys in the order they are
/// written (a key's documentation may refer to the one before it).
using Tree = nlohmann::ordered_json;

/// A bad settings file or value. The message names the file (when there is one)
/// and the key path.
class SettingsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The folder of the shipped settings files: config/ of the data folder
/// (common/io/install_layout.h), the source tree's config/ in a build tree.
std::string ConfigDir();

/// The settings file `name_or_path` names: a path (anything with a '/' or a
/// '.') as it is, or a name of ConfigDir()/`process`/: SettingsPath("paper",
/// "controller") is config/controller/paper.yaml.
std::string SettingsPath(const std::string& name_or_path, const std::string& process);

/// Parses a settings file into a tree: YAML (.yaml, .yml) or JSON (anything
/// else; // and /* */ comments allowed). Throws SettingsError naming the file
/// (and the line, for a syntax error). The top level must be a mapping.
Tree LoadTree(const std::string& path);

/// Parses YAML text (a whole document) into a tree; `what` names it in errors.
/// Scalars become booleans (true/false), integers, floating-point numbers
/// (including .inf/.nan, which the tables then reject) or strings, by YAML 1.2's
/// core schema; null stays null.
Tree TreeFromYaml(const std::string& text, const std::string& what);

/// A closed range of valid numbers; the default admits every finite number.
struct Range {
  double min = -std::numeric_limits<double>::max();
  double max = std::numeric_limits<double>::max();
};

/// Formats a number so that parsing it gives back the same double.
std::string FormatNumber(double value);
/// Formats an integer-valued bound ("-3", "100"; huge bounds as FormatNumber).
std::string FormatInteger(double value);

/// The settings of a struct T: one entry per key, in the order they are added,
/// which is the order they are written in.
template <class T>
class SettingsTable {
 public:
  /// A finite double in `range`; `unit` is printed beside it ("cm", "rad/s",
  /// "" for none).
  SettingsTable& Number(std::string key, double T::*field, Range range, std::string unit,
                        std::string doc) {
    Entry e{std::move(key), std::move(doc), std::move(unit), {}, {}, {}};
    e.read = [field, range](const Tree& v, T* out, const std::string& path) {
      out->*field = ReadNumber(v, range, path);
    };
    e.write = [field](const T& in) { return Tree(in.*field); };
    entries_.push_back(std::move(e));
    return *this;
  }

  /// An integer in `range` (bounds inclusive).
  SettingsTable& Integer(std::string key, int T::*field, Range range, std::string unit,
                         std::string doc) {
    Entry e{std::move(key), std::move(doc), std::move(unit), {}, {}, {}};
    e.read = [field, range](const Tree& v, T* out, const std::string& path) {
      out->*field = ReadInteger(v, range, path);
    };
    e.write = [field](const T& in) { return Tree(in.*field); };
    entries_.push_back(std::move(e));
    return *this;
  }

  /// true or false.
  SettingsTable& Flag(std::string key, bool T::*field, std::string doc) {
    Entry e{std::move(key), std::move(doc), "", {}, {}, {}};
    e.read = [field](const Tree& v, T* out, const std::string& path) {
      out->*field = ReadFlag(v, path);
    };
    e.write = [field](const T& in) { return Tree(in.*field); };
    entries_.push_back(std::move(e));
    return *this;
  }

  /// One of a list of names, each standing for a value of E.
  template <class E>
  SettingsTable& Choice(std::string key, E T::*field, std::vector<std::pair<std::string, E>> names,
                        std::string doc) {
    std::string listed;
    for (const auto& n : names) listed += (listed.empty() ? "" : " | ") + n.first;
    Entry e{std::move(key), std::move(doc) + " (" + listed + ")", "", {}, {}, {}};
    e.read = [field, names, listed](const Tree& v, T* out, const std::string& path) {
      if (v.is_string()) {
        for (const auto& n : names) {
          if (n.first == v.get<std::string>()) {
            out->*field = n.second;
            return;
          }
        }
      }
      throw SettingsError(path + ": expected one of " + listed + ", got " + Shown(v));
    };
    e.write = [field, names](const T& in) {
      for (const auto& n : names) {
        if (n.second == in.*field) return Tree(n.first);
      }
      return Tree("?");
    };
    entries_.push_back(std::move(e));
    return *this;
  }

  /// A nested struct, read and written as a mapping by its own table.
  template <class S>
  SettingsTable& Section(std::string key, S T::*field, SettingsTable<S> table, std::string doc) {
    Entry e{std::move(key), std::move(doc), "", {}, {}, {}};
    e.section_docs = table.Docs();
    e.read = [field, table](const Tree& v, T* out, const std::string& path) {
      table.Read(v, &(out->*field), path);
    };
    e.write = [field, table](const T& in) { return table.Write(in.*field); };
    entries_.push_back(std::move(e));
    return *this;
  }

  /// A fixed-size array of structs, as a list of exactly N mappings, each read
  /// and written by `element`'s table (an element's missing keys keep their
  /// value). `check`, when given, validates each element after it is read and
  /// throws SettingsError naming the element's path ("modules[0]").
  template <class E, std::size_t N>
  SettingsTable& List(
      std::string key, std::array<E, N> T::*field, SettingsTable<E> element, std::string doc,
      typename std::common_type<std::function<void(const E&, const std::string&)>>::type check =
          {}) {
    Entry e{std::move(key), std::move(doc), "", {}, {}, {}};
    e.read = [field, element, check](const Tree& v, T* out, const std::string& path) {
      if (!v.is_array() || v.size() != N) {
        throw SettingsError(path + ": expected a list of " + std::to_string(N) + " mappings");
      }
      std::array<E, N> values = out->*field;
      for (std::size_t i = 0; i < N; ++i) {
        const std::string p = path + "[" + std::to_string(i) + "]";
        element.Read(v[i], &values[i], p);
        if (check) check(values[i], p);
      }
      out->*field = values;
    };
    e.write = [field, element](const T& in) {
      Tree out = Tree::array();
      for (const E& value : in.*field) out.push_back(element.Write(value));
      return out;
    };
    entries_.push_back(std::move(e));
    return *this;
  }

  /// More keys of T itself, under a heading of their own: a section of the file
  /// that is not a nested struct (a flat struct's keys grouped by purpose).
  SettingsTable& Group(std::string key, SettingsTable<T> table, std::string doc) {
    Entry e{std::move(key), std::move(doc), "", {}, {}, {}};
    e.section_docs = table.Docs();
    e.read = [table](const Tree& v, T* out, const std::string& path) { table.Read(v, out, path); };
    e.write = [table](const T& in) { return table.Write(in); };
    entries_.push_back(std::move(e));
    return *this;
  }

  /// A value with a reader and a writer of its own (a pose, a fixed-size array).
  /// `read` throws SettingsError (or any std::exception, which is reported with
  /// the key path) for a bad value.
  SettingsTable& Custom(std::string key,
                        std::function<void(const Tree&, T*, const std::string&)> read,
                        std::function<Tree(const T&)> write, std::string unit, std::string doc) {
    entries_.push_back(Entry{
        std::move(key), std::move(doc), std::move(unit), std::move(read), std::move(write), {}});
    return *this;
  }

  /// Changes the fields of `*value` whose keys `tree` gives (a mapping).
  /// `path` prefixes the key path in messages ("" at the top). Throws
  /// SettingsError for an unknown key or a bad value; `*value` may then be
  /// partly changed.
  void Read(const Tree& tree, T* value, const std::string& path = "") const {
    if (!tree.is_object()) {
      throw SettingsError((path.empty() ? std::string("settings") : path) +
                          ": expected a mapping of keys, got " + Shown(tree));
    }
    for (auto it = tree.begin(); it != tree.end(); ++it) {
      const std::string key_path = path.empty() ? it.key() : path + "." + it.key();
      const Entry* entry = Find(it.key());
      if (entry == nullptr) {
        throw SettingsError(key_path + ": unknown setting (known here: " + Known() + ")");
      }
      try {
        entry->read(it.value(), value, key_path);
      } catch (const SettingsError&) {
        throw;
      } catch (const std::exception& e) {
        throw SettingsError(key_path + ": " + e.what());
      }
    }
  }

  /// Every key of `value`.
  Tree Write(const T& value) const {
    Tree out = Tree::object();
    for (const Entry& e : entries_) out[e.key] = e.write(value);
    return out;
  }

  /// The documentation tree: for each key, {"doc", "unit"} or, for a section,
  /// {"doc", "keys": {...}}; used to comment the YAML that ToYaml writes.
  Tree Docs() const {
    Tree out = Tree::object();
    for (const Entry& e : entries_) {
      Tree d = {{"doc", e.doc}};
      if (!e.unit.empty()) d["unit"] = e.unit;
      if (!e.section_docs.is_null()) d["keys"] = e.section_docs;
      out[e.key] = d;
    }
    return out;
  }

  /// The key names, in order.
  std::vector<std::string> Keys() const {
    std::vector<std::string> keys;
    for (const Entry& e : entries_) keys.push_back(e.key);
    return keys;
  }

  // Value readers shared by the entries (public for Custom readers).
  static double ReadNumber(const Tree& v, Range range, const std::string& path) {
    if (!v.is_number()) throw SettingsError(path + ": expected a number, got " + Shown(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) throw SettingsError(path + ": expected a finite number");
    if (x < range.min || x > range.max) {
      throw SettingsError(path + ": " + FormatNumber(x) + " is outside [" +
                          FormatNumber(range.min) + ", " + FormatNumber(range.max) + "]");
    }
    return x;
  }
  static int ReadInteger(const Tree& v, Range range, const std::string& path) {
    if (!v.is_number_integer()) {
      throw SettingsError(path + ": expected an integer, got " + Shown(v));
    }
    const double x = v.get<double>();
    if (x < range.min || x > range.max) {
      throw SettingsError(path + ": " + v.dump() + " is outside [" + FormatInteger(range.min) +
                          ", " + FormatInteger(range.max) + "]");
    }
    return v.get<int>();
  }
  static bool ReadFlag(const Tree& v, const std::string& path) {
    if (!v.is_boolean()) throw SettingsError(path + ": expected true or false, got " + Shown(v));
    return v.get<bool>();
  }
  static std::string Shown(const Tree& v) {
    return v.is_string() ? "'" + v.get<std::string>() + "'" : v.dump();
  }

 private:
  struct Entry {
    std::string key;
    std::string doc;
    std::string unit;
    std::function<void(const Tree&, T*, const std::string&)> read;
    std::function<Tree(const T&)> write;
    Tree section_docs;  // null unless a section
  };

  const Entry* Find(const std::string& key) const {
    for (const Entry& e : entries_) {
      if (e.key == key) return &e;
    }
    return nullptr;
  }
  std::string Known() const {
    std::string known;
    for (const Entry& e : entries_) known += (known.empty() ? "" : ", ") + e.key;
    return known;
  }

  std::vector<Entry> entries_;
};

/// Reads the file at `path` into `*value` through `table` (only the keys the
/// file gives change). Throws SettingsError "<path>: <key path>: <problem>".
template <class T>
void ReadFile(const std::string& path, const SettingsTable<T>& table, T* value) {
  const Tree tree = LoadTree(path);
  try {
    table.Read(tree, value);
  } catch (const SettingsError& e) {
    throw SettingsError(path + ": " + e.what());
  }
}

/// YAML text of `tree` (as SettingsTable::Write gives it), each key preceded by
/// its documentation from `docs` (SettingsTable::Docs) as a comment, under a
/// header comment `title`. Reading the text back gives the same tree.
std::string ToYaml(const Tree& tree, const Tree& docs, const std::string& title);

}  // namespace vsgrasp::settings
