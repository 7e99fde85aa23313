#include "common/mark/registry.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/mark/payload.h"

namespace vsgrasp {

void TagRegistry::Set(int id, const std::string& payload_text) {
  if (id < 0 || id > kMaxId) {
    throw std::invalid_argument("registry: tag id " + std::to_string(id) +
                                " is outside tag36h11 (0.." + std::to_string(kMaxId) + ")");
  }
  const PayloadDecodeResult r = DecodePayload(payload_text);
  if (!r.ok) {
    throw std::invalid_argument("registry: tag " + std::to_string(id) + ": payload \"" +
                                payload_text + "\": " + r.error);
  }
  entries_[id] = payload_text;
}

std::optional<std::string> TagRegistry::Lookup(int id) const {
  const auto it = entries_.find(id);
  if (it == entries_.end()) return std::nullopt;
  return it->second;
}

nlohmann::json TagRegistry::ToJson() const {
  nlohmann::json tags = nlohmann::json::array();
  for (const auto& [id, payload] : entries_) tags.push_back({{"id", id}, {"payload", payload}});
  return {{"family", "tag36h11"}, {"tags", tags}};
}

TagRegistry TagRegistry::FromJson(const nlohmann::json& json) {
  if (!json.is_object()) throw std::invalid_argument("registry: expected a JSON object");
  if (!json.contains("family") || json["family"] != "tag36h11") {
    throw std::invalid_argument("registry: \"family\" must be \"tag36h11\"");
  }
  if (!json.contains("tags") || !json["tags"].is_array()) {
    throw std::invalid_argument("registry: \"tags\" must be an array");
  }
  TagRegistry registry;
  for (size_t i = 0; i < json["tags"].size(); ++i) {
    const nlohmann::json& entry = json["tags"][i];
    const std::string where = "registry: tags[" + std::to_string(i) + "]";
    if (!entry.is_object() || !entry.contains("id") || !entry["id"].is_number_integer() ||
        !entry.contains("payload") || !entry["payload"].is_string()) {
      throw std::invalid_argument(where + ": expected {\"id\": integer, \"payload\": string}");
    }
    const int id = entry["id"].get<int>();
    if (registry.entries_.count(id)) {
      throw std::invalid_argument(where + ": duplicate id " + std::to_string(id));
    }
    registry.Set(id, entry["payload"].get<std::string>());
  }
  return registry;
}

TagRegistry TagRegistry::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("registry: cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  try {
    return FromJson(nlohmann::json::parse(text.str()));
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(path + ": " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

void TagRegistry::Save(const std::string& path) const {
  std::ofstream out(path);
  out << ToJson().dump(2) << "\n";
  if (!out) throw std::runtime_error("registry: cannot write " + path);
}

}  // namespace vsgrasp
