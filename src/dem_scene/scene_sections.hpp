// The sections of a scene file (particles, material, contact, drag, walls, record, box_control, stability)
// read into dem::Scene, each problem reported through the DiagnosticContext at its JSON pointer.
//
// Internal to pressrig_dem_scene: called once per file by parse_scene on the loading thread.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "dem_scene/scene_fields.hpp"
#include "sim/dem/scene.hpp"

namespace pressrig::dem_scene {

// Fills `scene` from the parsed document; relative particle paths are resolved against `base_dir`.
void read_scene(const DiagnosticContext& context, const nlohmann::json& document,
                const std::filesystem::path& base_dir, dem::Scene& scene);

}  // namespace pressrig::dem_scene
