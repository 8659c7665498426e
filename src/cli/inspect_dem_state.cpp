#include "cli/inspect_dem_state.hpp"

#include <cstdint>
#include <nlohmann/json.hpp>

#include "cli/inspect_dem.hpp"
#include "cli/report_text.hpp"
#include "dem_scene/dem_state_file.hpp"

namespace pressrig::cli {

namespace {

using dem::Vec3;

struct ContactCounts {
  std::uint64_t touching = 0;
  std::uint64_t sliding = 0;
};

ContactCounts wall_contacts(const dem::WallContacts& contacts) {
  ContactCounts counts;
  for (std::size_t i = 0; i < contacts.touching.size(); ++i) {
    counts.touching += contacts.touching[i] != 0;
    counts.sliding += contacts.sliding[i] != 0;
  }
  return counts;
}

ContactCounts pair_contacts(const dem::NeighbourList::State& list) {
  ContactCounts counts;
  for (const dem::NeighbourEntry& e : list.entries) {
    counts.touching += e.touching != 0;
    counts.sliding += e.sliding != 0;
  }
  return counts;
}

std::string vector_text(const Vec3& v, const char* unit) {
  std::string text = "(";  // appended, not "(" + ...: GCC 12 warns of an overlapping copy there (-Wrestrict)
  text += plain_number(v.x()) + ", " + plain_number(v.y()) + ", " + plain_number(v.z()) + ") " + unit;
  return text;
}

std::string periodic_text(const dem::Box& box) {
  std::string periodic, bounded;
  for (std::size_t k = 0; k < 3; ++k) {
    std::string& list = box.periodic[k] ? periodic : bounded;
    list += (list.empty() ? "" : ", ") + std::string(dem::axis_name(k));
  }
  if (periodic.empty()) return "bounded in every axis";
  return "periodic in " + periodic + (bounded.empty() ? "" : ", bounded in " + bounded);
}

void print_text(const std::string& path, const dem_scene::LoadedDemState& loaded, std::ostream& out) {
  const dem_scene::DemStateInfo& info = loaded.info;
  const dem::DemState& state = loaded.state;
  const ContactCounts pairs = pair_contacts(state.neighbours);
  out << "state file      " << path << "\n"
      << "DEM scene       " << info.scene_name << "\n"
      << "scene sha256    " << info.scene_sha256 << "\n"
      << "software        " << info.software_version << "\n"
      << "written         " << info.written_time << "\n"
      << "time step       " << number(info.time_step, "s") << " (the saving run's, which did "
      << info.steps_done << " steps)\n"
      << "state           " << number(state.time, "s") << " after " << state.steps << " steps\n"
      << "grains          " << state.particles.size() << "\n"
      << "neighbours      " << state.neighbours.entries.size() << " entries (pairs within the skin of "
      << number(state.neighbours.skin, "m") << ")\n"
      << "contacts        " << pairs.touching << " touching grain pairs, " << pairs.sliding << " sliding\n"
      << "box             " << vector_text(state.box.lo, "m") << " .. " << vector_text(state.box.hi, "m")
      << ", " << periodic_text(state.box) << "\n"
      << "walls           " << state.walls.size() << "\n";
  for (std::size_t w = 0; w < state.walls.size(); ++w) {
    const dem::Wall& wall = state.walls[w];
    const ContactCounts contacts = wall_contacts(state.wall_contacts[w]);
    out << "  " << wall.name << ": " << (wall.shape == dem::WallShape::plane ? "plane" : "cylinder") << " at "
        << vector_text(wall.point, "m");
    if (wall.shape == dem::WallShape::cylinder) out << ", radius " << number(wall.radius, "m");
    out << ", velocity " << vector_text(wall.velocity, "m/s") << ": " << contacts.touching
        << " grains touching, " << contacts.sliding << " sliding\n";
  }
}

nlohmann::json vector_json(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

nlohmann::json to_json(const std::string& path, const dem_scene::LoadedDemState& loaded) {
  const dem_scene::DemStateInfo& info = loaded.info;
  const dem::DemState& state = loaded.state;
  const ContactCounts pairs = pair_contacts(state.neighbours);
  nlohmann::json report;
  report["file"] = path;
  report["format"] = dem_scene::dem_state_format;
  report["format_version"] = dem_scene::dem_state_format_version;
  report["scene_name"] = info.scene_name;
  report["scene_sha256"] = info.scene_sha256;
  report["software_version"] = info.software_version;
  report["written_time"] = info.written_time;
  report["time_step"] = info.time_step;
  report["steps_done"] = info.steps_done;
  report["time"] = state.time;
  report["steps"] = state.steps;
  report["grains"] = state.particles.size();
  report["neighbours"] = {{"entries", state.neighbours.entries.size()},
                          {"skin", state.neighbours.skin},
                          {"touching", pairs.touching},
                          {"sliding", pairs.sliding}};
  report["box"] = {
      {"lo", vector_json(state.box.lo)}, {"hi", vector_json(state.box.hi)}, {"periodic", state.box.periodic}};
  nlohmann::json walls = nlohmann::json::array();
  for (std::size_t w = 0; w < state.walls.size(); ++w) {
    const dem::Wall& wall = state.walls[w];
    const ContactCounts contacts = wall_contacts(state.wall_contacts[w]);
    walls.push_back({{"name", wall.name},
                     {"shape", wall.shape == dem::WallShape::plane ? "plane" : "cylinder"},
                     {"point", vector_json(wall.point)},
                     {"normal", vector_json(wall.normal)},
                     {"radius", wall.radius},
                     {"velocity", vector_json(wall.velocity)},
                     {"touching", contacts.touching},
                     {"sliding", contacts.sliding}});
  }
  report["walls"] = walls;
  report["units"] = {{"time_step", "s"}, {"time", "s"},  {"skin", "m"},   {"lo", "m"},
                     {"hi", "m"},        {"point", "m"}, {"radius", "m"}, {"velocity", "m/s"}};
  return report;
}

}  // namespace

int inspect_dem_state(const std::string& path, bool json, std::ostream& out, std::ostream& err) {
  return inspect_exit_code(path, err, [&] {
    // All of it, not the attributes alone: arrays of the wrong shape or type are refused here; what the
    // arrays say (rows, partners, flags) is checked only by a run that continues from them.
    const dem_scene::LoadedDemState loaded = dem_scene::read_dem_state_file(path);
    if (json) {
      out << to_json(path, loaded).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    } else {
      print_text(path, loaded, out);
    }
  });
}

}  // namespace pressrig::cli
