// Fuzz target: scene text through what `pressrig dem` does before it writes anything (parse, build and check
// the packing, check the time step), then a few steps of the run. A scene is refused with SceneError (or
// SceneFileError for a particle file that cannot be read), or it runs: run_scene may not refuse what
// prepare_scene accepted, since by then the CLI has replaced the output file.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>

#include "dem_scene/load_scene.hpp"
#include "fuzz_support.hpp"
#include "sim/dem/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pressrig;
  dem_scene::LoadedScene loaded;
  loaded.path = "/nonexistent-fuzz-dir/scene.json";
  loaded.text.assign(reinterpret_cast<const char*>(data), size);
  dem_scene::PreparedScene prepared;
  try {
    // Particle and state files resolve into a directory that does not exist: only generators build.
    loaded.scene = dem_scene::parse_scene(loaded.text, loaded.path, "/nonexistent-fuzz-dir");
    // A few thousand grains at most, so that one input takes milliseconds.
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
