#include "common/io/settings.h"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include "common/io/install_layout.h"

namespace vsgrasp::settings {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// A plain (unquoted) YAML scalar by YAML 1.2's core schema.
Tree PlainScalar(const std::string& s) {
  static const std::regex kNull("~|null|Null|NULL|");
  static const std::regex kTrue("true|True|TRUE");
  static const std::regex kFalse("false|False|FALSE");
  static const std::regex kInt("[-+]?[0-9]+");
  static const std::regex kFloat("[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?");
  static const std::regex kInf("[-+]?\\.(inf|Inf|INF)");
  static const std::regex kNan("\\.(nan|NaN|NAN)");
  if (std::regex_match(s, kNull)) return nullptr;
  if (std::regex_match(s, kTrue)) return true;
  if (std::regex_match(s, kFalse)) return false;
  if (std::regex_match(s, kInt)) {
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (errno == 0) return v;
    return std::strtod(s.c_str(), nullptr);  // too large for an integer: a number still
  }
  if (std::regex_match(s, kFloat)) return std::strtod(s.c_str(), nullptr);
  // Non-finite numbers are kept as numbers so that the tables can name the
  // problem ("expected a finite number") rather than call them strings.
  if (std::regex_match(s, kInf)) {
    return s[0] == '-' ? -std::numeric_limits<double>::infinity()
                       : std::numeric_limits<double>::infinity();
  }
  if (std::regex_match(s, kNan)) return std::numeric_limits<double>::quiet_NaN();
  return s;
}

Tree FromYamlNode(const YAML::Node& node, const std::string& what, const std::string& path) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return nullptr;
    case YAML::NodeType::Scalar:
      // yaml-cpp tags quoted scalars "!" and plain ones "?".
      if (node.Tag() == "!") return node.Scalar();
      return PlainScalar(node.Scalar());
    case YAML::NodeType::Sequence: {
      Tree out = Tree::array();
      for (std::size_t i = 0; i < node.size(); ++i) {
        out.push_back(FromYamlNode(node[i], what, path + "[" + std::to_string(i) + "]"));
      }
      return out;
    }
    case YAML::NodeType::Map: {
      Tree out = Tree::object();
      for (const auto& kv : node) {
        if (!kv.first.IsScalar())
          throw SettingsError(what + ": " + path + ": a key must be a name");
        const std::string key = kv.first.Scalar();
        const std::string key_path = path.empty() ? key : path + "." + key;
        if (out.contains(key)) throw SettingsError(what + ": " + key_path + ": given twice");
        out[key] = FromYamlNode(kv.second, what, key_path);
      }
      return out;
    }
  }
  return nullptr;
}

// A string as a YAML double-quoted scalar (JSON's escapes are YAML's).
std::string Quoted(const std::string& s) { return Tree(s).dump(); }

// A key as written: bare when it is a plain name, else quoted.
std::string KeyText(const std::string& key) {
  static const std::regex kName("[A-Za-z_][A-Za-z0-9_]*");
  return std::regex_match(key, kName) ? key : Quoted(key);
}

std::string ScalarText(const Tree& v) {
  if (v.is_string()) return Quoted(v.get<std::string>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_null()) return "null";
  if (v.is_number_integer()) return v.dump();
  if (v.is_number()) return FormatNumber(v.get<double>());
  return v.dump();
}

std::string FlowText(const Tree& v) {
  if (v.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + FlowText(v[i]);
    return s + "]";
  }
  if (v.is_object()) {
    std::string s = "{";
    bool first = true;
    for (auto it = v.begin(); it != v.end(); ++it) {
      s += (first ? "" : ", ") + KeyText(it.key()) + ": " + FlowText(it.value());
      first = false;
    }
    return s + "}";
  }
  return ScalarText(v);
}

void WriteMapping(const Tree& tree, const Tree& docs, int indent, std::ostringstream& out) {
  const std::string pad(indent, ' ');
  for (auto it = tree.begin(); it != tree.end(); ++it) {
    const Tree* doc = docs.is_object() && docs.contains(it.key()) ? &docs[it.key()] : nullptr;
    if (doc != nullptr && doc->contains("doc") && !(*doc)["doc"].get<std::string>().empty()) {
      std::string line = (*doc)["doc"].get<std::string>();
      if (doc->contains("unit")) line += " [" + (*doc)["unit"].get<std::string>() + "]";
      out << pad << "# " << line << "\n";
    }
    const Tree& v = it.value();
    if (v.is_object() && !v.empty()) {
      out << pad << KeyText(it.key()) << ":\n";
      WriteMapping(v, doc != nullptr && doc->contains("keys") ? (*doc)["keys"] : nullptr,
                   indent + 2, out);
    } else if (v.is_array() && !v.empty() && (v[0].is_array() || v[0].is_object())) {
      // A list of lists or mappings: one element a line, each in flow style.
      out << pad << KeyText(it.key()) << ":\n";
      for (const Tree& element : v) out << pad << "  - " << FlowText(element) << "\n";
    } else {
      out << pad << KeyText(it.key()) << ": " << FlowText(v) << "\n";
    }
  }
}

}  // namespace

std::string ConfigDir() { return io::DataPath("config"); }

std::string SettingsPath(const std::string& name_or_path, const std::string& process) {
  if (name_or_path.find('/') != std::string::npos || name_or_path.find('.') != std::string::npos) {
    return name_or_path;
  }
  return ConfigDir() + "/" + process + "/" + name_or_path + ".yaml";
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  char buf[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  std::string s = buf;
  // Keep a number written as a float a float: "2" would read back as an integer.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string FormatInteger(double value) {
  if (std::abs(value) < 1e15) return std::to_string(static_cast<long long>(value));
  return FormatNumber(value);
}

Tree TreeFromYaml(const std::string& text, const std::string& what) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw SettingsError(what + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (root.IsNull()) return Tree::object();  // an empty file sets nothing
  if (!root.IsMap()) throw SettingsError(what + ": expected a mapping of keys at the top");
  return FromYamlNode(root, what, "");
}

Tree LoadTree(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SettingsError(path + ": cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  if (EndsWith(path, ".yaml") || EndsWith(path, ".yml")) return TreeFromYaml(text, path);
  Tree tree;
  try {
    tree = nlohmann::ordered_json::parse(text, nullptr, /*allow_exceptions=*/true,
                                         /*ignore_comments=*/true);
  } catch (const Tree::parse_error& e) {
    throw SettingsError(path + ": " + e.what());
  }
  if (!tree.is_object()) throw SettingsError(path + ": expected an object of keys at the top");
  return tree;
}

std::string ToYaml(const Tree& tree, const Tree& docs, const std::string& title) {
  std::ostringstream out;
  std::istringstream lines(title);
  for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
  WriteMapping(tree, docs, 0, out);
  return out.str();
}

}  // namespace vsgrasp::settings
