#pragma once

// The perception process's tuning knobs as a settings file (common/io/settings.h):
// the ring detector's, the code reader's and MarkDetector's plain fields, by
// the names they have in ring_detector.h, code_reader.h and mark_detector.h.
// The camera matrix and the tag registry are not settings: they come from the
// camera (CAMERA_INFO, --camera) and --registry.

#include <string>

#include "common/io/settings.h"
#include "perception/mark_detector.h"

namespace vsgrasp {

/// Keys: "ring" (RingDetectorConfig), "code" (CodeReaderConfig), and
/// MarkDetectorConfig's own fields at the top.
settings::SettingsTable<MarkDetectorConfig> MarkDetectorSettings();

/// `config` as a settings file (YAML, every key documented).
std::string MarkDetectorSettingsYaml(const MarkDetectorConfig& config);

}  // namespace vsgrasp
