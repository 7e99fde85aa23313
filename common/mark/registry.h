#pragma once

// The AprilTag variant's registry: which object record (payload text, see
// common/mark/payload.h) a tag36h11 id stands for. A tag carries no text, so this
// file is what makes an AprilTag mark's detection look like a QR mark's
// downstream: same payload, looked up instead of decoded.
//
// File format (JSON):
//   {"family": "tag36h11",
//    "tags": [{"id": 0, "payload": "Cu108*08*12gMmf"},
//             {"id": 7, "payload": "Bo201*07*25pLua;v1;D060"}]}
// Every payload must decode (DecodePayload); ids are unique and in 0..586.

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace vsgrasp {

class TagRegistry {
 public:
  /// tag36h11 ids.
  static constexpr int kMaxId = 586;

  /// Adds or replaces the payload of `id`. Throws std::invalid_argument if the
  /// id is out of range or the payload does not decode (message names the field).
  void Set(int id, const std::string& payload_text);

  /// The payload text of `id`, or nullopt if the id is not registered.
  std::optional<std::string> Lookup(int id) const;

  const std::map<int, std::string>& entries() const { return entries_; }

  nlohmann::json ToJson() const;
  /// Throws std::invalid_argument naming the bad entry.
  static TagRegistry FromJson(const nlohmann::json& json);

  /// Loads a registry file; throws std::invalid_argument (unreadable file, bad
  /// JSON, bad entry), with the path in the message.
  static TagRegistry Load(const std::string& path);
  /// Writes the file (pretty-printed, ids ascending); throws std::runtime_error
  /// if it cannot be written.
  void Save(const std::string& path) const;

 private:
  std::map<int, std::string> entries_;
};

}  // namespace vsgrasp
