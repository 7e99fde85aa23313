#pragma once

// The controller's settings as a file (common/io/settings.h): every field of
// ServoConfig (servo_config.h) by its own name, grouped in the file by the
// phase or part it tunes (safety, search, approach, look, move, gripper, lift,
// deliver) and by the nested structs (gains, grasp, arm_limits, base_limits,
// motion, look_and_move). The one exception is ServoConfig::taught, a recorded
// desired image: data, not a setting.
//
// config/controller/ ships default.yaml (every key, the built-in defaults; a
// test keeps it equal to them) and paper.yaml (only what the reference's
// configuration changes). A settings name without a '/' or an extension is a
// file of that folder: `--config paper` reads config/controller/paper.yaml.

#include <string>

#include "common/io/settings.h"
#include "controller/servo_config.h"

namespace vsgrasp {

/// The table of every setting.
settings::SettingsTable<ServoConfig> ServoSettingsTable();

/// The settings file `name_or_path` names: a path (anything with a '/' or a
/// '.'), or a name of config/controller/ ("default", "paper").
std::string ServoSettingsPath(const std::string& name_or_path);

/// The built-in defaults with the file `name_or_path` read over them. Throws
/// settings::SettingsError naming the file and the key.
ServoConfig LoadServoConfig(const std::string& name_or_path);

/// `config` as YAML with every key documented, headed by `title`.
std::string ServoConfigYaml(const ServoConfig& config, const std::string& title);

}  // namespace vsgrasp
