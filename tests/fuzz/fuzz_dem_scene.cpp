// Fuzz target: scene text through what `pressrig dem` does before it writes anything (parse, build and check
// the packing, check the time step), then a few steps of the run. An input that starts with '{' is the
// scene's text; any other edits one of the shipped scenes (its first byte picks which; fuzz::edited_json). A
// scene is refused with SceneError (or SceneFileError for a particle file that cannot be read), or it runs:
// run_scene may not refuse what prepare_scene accepted, since by then the CLI has replaced the output file.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "dem_scene/load_scene.hpp"
#include "fuzz_support.hpp"
#include "sim/dem/scene.hpp"

namespace {

const std::vector<nlohmann::json>& shipped_scenes() {
  static const std::vector<nlohmann::json> files = [] {
    std::vector<std::filesystem::path> paths;
    for (const auto& entry : std::filesystem::directory_iterator(PRESSRIG_SOURCE_DIR "/sim/dem/scenes"))
      if (entry.path().extension() == ".json") paths.push_back(entry.path());
    std::sort(paths.begin(), paths.end());  // the same order on every machine
    std::vector<nlohmann::json> documents;
    for (const auto& path : paths) documents.push_back(pressrig::fuzz::json_file(path));
    return documents;
  }();
  return files;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pressrig;
  if (size == 0) return 0;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const auto& shipped = shipped_scenes();
  dem_scene::LoadedScene loaded;
  // In the shipped scenes' directory, so that their particle files are found (the state files of
  // step_strain/ are made by other runs, and are missing here).
  loaded.path = PRESSRIG_SOURCE_DIR "/sim/dem/scenes/fuzz-input.json";
  loaded.text = input.front() == '{'
                    ? std::string(input)
                    : fuzz::edited_json(shipped[static_cast<unsigned char>(input.front()) % shipped.size()],
                                        input.substr(1));
  dem_scene::PreparedScene prepared;
  try {
    loaded.scene = dem_scene::parse_scene(loaded.text, loaded.path, PRESSRIG_SOURCE_DIR "/sim/dem/scenes");
    // A few thousand generated grains at most, so that one input takes milliseconds.
    constexpr std::uint64_t memory_for_grains = 4U << 20U;
    prepared = dem_scene::prepare_scene(loaded, memory_for_grains);
  } catch (const dem_scene::SceneError& error) {
    fuzz::require(!error.diagnostics().empty(), "a SceneError carries its diagnostics");
    for (const auto& diagnostic : error.diagnostics())
      fuzz::require(!diagnostic.message.empty(), "every diagnostic has a message");
    return 0;
  } catch (const dem_scene::SceneFileError& error) {
    fuzz::require(error.what()[0] != '\0', "an unreadable particle file says why");
    return 0;
  }
  dem::Scene scene = loaded.scene;
  scene.threads = 1;
  scene.steps = std::min<std::uint64_t>(scene.steps, 20);
  const dem::SceneResult result = dem::run_scene(scene, std::move(prepared.packing));
  fuzz::require(result.steps_done <= scene.steps, "a run does no more steps than asked");
  return 0;
}
