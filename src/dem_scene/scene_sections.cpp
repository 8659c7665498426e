#include "dem_scene/scene_sections.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "dem_scene/load_scene.hpp"
#include "dem_scene/scene_fields.hpp"

namespace pressrig::dem_scene {

using nlohmann::json;
namespace dims = units::dims;

namespace {

constexpr units::Dimension viscosity_dim{-1, 1, -1};    // Pa s
constexpr units::Dimension drag_coefficient{0, 1, -1};  // kg/s
constexpr units::Dimension eta_n0_dim{-1, 0, -1};       // 1/(m s)
// About 0.8 KB per grain (docs/dem.md): 1e8 grains is beyond this machine already; larger is a typo.
constexpr std::uint64_t max_generated_grains = 100'000'000;

// The stiffness may be given as the shear modulus G or as Young's modulus E (G = E / (2 (1 + nu))), the one
// that tables of materials, and Chung and Ooi's benchmarks, give.
void read_material(SceneFields f, dem::Material& m, bool rigid_allowed) {
  if (!f.check_object({"shear_modulus", "young_modulus", "poisson_ratio", "density"})) return;
  f.read("poisson_ratio", m.poisson_ratio, dims::dimensionless);
  f.read("density", m.density, dims::density);
  const char* stiffness = f.has("young_modulus") ? "young_modulus" : "shear_modulus";
  if (f.has("young_modulus") && f.has("shear_modulus"))
    f.error("young_modulus", "give either shear_modulus or young_modulus, not both");
  double modulus = f.has("young_modulus") ? m.youngs_modulus() : m.shear_modulus;
  f.read(stiffness, modulus, dims::stress, rigid_allowed);
  f.require(stiffness, modulus > 0.0 && (rigid_allowed || std::isfinite(modulus)),
            rigid_allowed ? "must be > 0 (\"infinity\": rigid)" : "must be > 0 and finite");
  m.shear_modulus = f.has("young_modulus") ? modulus / (2.0 * (1.0 + m.poisson_ratio)) : modulus;
  f.require("poisson_ratio", m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5, "must lie in (-1, 0.5)");
  f.require("density", m.density > 0.0 && std::isfinite(m.density), "must be > 0 and finite");
}

void read_contact(SceneFields f, dem::ContactParameters& c) {
  if (!f.check_object(
          {"friction", "gamma_n", "gamma_t", "eta_n0", "eta_tangential_ratio", "forbid_attraction"}))
    return;
  f.read("friction", c.friction, dims::dimensionless, true);
  if (auto v = f.number("gamma_n")) c.gamma_n = *v;  // kg/(s m^(1/2)): not expressible in the unit grammar
  if (auto v = f.number("gamma_t")) c.gamma_t = *v;
  f.read("eta_n0", c.eta_n0, eta_n0_dim);
  f.read("eta_tangential_ratio", c.eta_tangential_ratio, dims::dimensionless);
  f.read("forbid_attraction", c.forbid_attraction);
  f.require("friction", c.friction >= 0.0, "must be >= 0 (\"infinity\": no sliding)");
  // the values as read, so that a quantity given as text ("-1") is checked as well as a number
  for (const auto& [key, value] :
       {std::pair{"gamma_n", c.gamma_n}, std::pair{"gamma_t", c.gamma_t}, std::pair{"eta_n0", c.eta_n0},
        std::pair{"eta_tangential_ratio", c.eta_tangential_ratio}})
    f.require(key, value >= 0.0 && std::isfinite(value), "must be >= 0 and finite");
}

void read_drag(SceneFields f, dem::GlobalDrag& d) {
  if (!f.check_object({"viscosity", "fixed_coefficient", "rotational"})) return;
  f.read("viscosity", d.viscosity, viscosity_dim);
  f.read("fixed_coefficient", d.fixed_coefficient, drag_coefficient);
  f.read("rotational", d.rotational);
  f.require("viscosity", d.viscosity >= 0.0 && std::isfinite(d.viscosity), "must be >= 0 and finite");
  f.require("fixed_coefficient", d.fixed_coefficient >= 0.0 && std::isfinite(d.fixed_coefficient),
            "must be >= 0 and finite");
  if (f.has("viscosity") && f.has("fixed_coefficient"))
    f.error("fixed_coefficient",
            "give either viscosity (Stokes drag 6 pi eta r) or fixed_coefficient, not both");
  // the torque is the viscosity's, 8 pi eta r^3 omega; a fixed coefficient has none to give
  if (f.has("fixed_coefficient") && f.has("rotational") && d.rotational)
    f.error(
        "rotational",
        "the rotational drag (8 pi eta r^3 omega) comes with viscosity only: fixed_coefficient, as LAMMPS's "
        "fix viscous, applies no torque (leave rotational out, or false)");
}

// A radius the run can work with: far outside [1e-30 m, 1e30 m] a grain's volume and mass leave a double's
// range (1e150 m overflowed the generator's positions, 1e-110 m gave a box of length 0), and the problem
// then surfaced as an internal message instead of at the radius.
void require_grain_radius(const SceneFields& f, double radius) {
  const bool positive = radius > 0.0 && std::isfinite(radius);
  f.require("radius", positive, "must be > 0 and finite");
  if (positive)
    f.require(
        "radius", radius >= 1e-30 && radius <= 1e30,
        "must lie in [1e-30 m, 1e30 m]: beyond, a grain's volume and mass (4/3 pi r^3 rho) leave the range "
        "of a double");
}

// Returns whether the grain's centre was read (a missing or malformed one is reported here, once).
bool read_listed_grain(SceneFields f, dem::ListedGrain& g) {
  if (!f.check_object({"id", "position", "radius", "velocity", "angular_velocity"})) return false;
  if (auto id = f.integer("id")) {
    g.id = *id;
    f.require("id", *id >= 1, "must be >= 1 (grain ids start at 1, as the list's places and LAMMPS's do)");
  }
  const auto x = f.vector("position", dims::length);
  if (x)
    g.position = *x;
  else if (!f.has("position"))
    f.error("position", "missing: the grain's centre [x, y, z]");
  if (!f.has("radius")) f.error("radius", "missing: the grain's radius");
  f.read("radius", g.radius, dims::length);
  require_grain_radius(f, g.radius);
  if (auto v = f.vector("velocity", dims::velocity)) g.velocity = *v;
  if (auto w = f.vector("angular_velocity", dims::angular_velocity)) g.angular_velocity = *w;
  return x.has_value();
}

// A listed source's grains and box: `grains` an array of grain objects, `box` {lo, hi}.
void read_listed(const DiagnosticContext& context, SceneFields& f, dem::ParticleSource& p) {
  std::vector<bool> centred;  // per grain: its centre was read, so it can be checked against the box
  if (const json* grains = f.raw("grains")) {
    if (!grains->is_array() || grains->empty()) {
      f.error("grains", "expected a non-empty array of grains, got " + quoted(*grains));
    } else {
      p.grains.resize(grains->size());
      centred.assign(grains->size(), false);
      // the ids as the grains will carry them: given, or the place in the list
      std::map<std::int64_t, std::size_t> first_with_id;
      for (std::size_t k = 0; k < grains->size(); ++k) {
        const std::string pointer = f.pointer_of("grains") + "/" + std::to_string(k);
        centred[k] = read_listed_grain(SceneFields(context, pointer, (*grains)[k]), p.grains[k]);
        const std::int64_t id = p.grains[k].id_at(k);
        if (const auto [at, fresh] = first_with_id.emplace(id, k); !fresh)
          context.error(pointer, "grain id " + std::to_string(id) + " is already grain " +
                                     std::to_string(at->second) +
                                     "'s (ids default to the place in the list, from 1)");
      }
    }
  } else {
    f.error("grains", "missing: the grains, [{\"position\": [...], \"radius\": ...}, ...]");
  }
  if (const json* box = f.raw("box")) {
    SceneFields b(context, f.pointer_of("box"), *box);
    if (!b.check_object({"lo", "hi"})) return;
    for (const char* corner : {"lo", "hi"})
      if (!b.has(corner)) b.error(corner, "missing: the box's corner [x, y, z]");
    const auto lo = b.vector("lo", dims::length), hi = b.vector("hi", dims::length);
    if (lo) p.box.lo = *lo;
    if (hi) p.box.hi = *hi;
    if (!lo || !hi) return;
    if (!(p.box.hi.array() > p.box.lo.array()).all()) {
      b.error("hi", "must exceed lo on every axis");
      return;
    }
    for (std::size_t k = 0; k < p.grains.size(); ++k)
      if (centred[k] && !((p.grains[k].position.array() >= p.box.lo.array()).all() &&
                          (p.grains[k].position.array() < p.box.hi.array()).all()))
        context.error(f.pointer_of("grains") + "/" + std::to_string(k) + "/position",
                      "the grain's centre lies outside the box (/particles/box)");
  } else {
    f.error("box", "missing: the domain, {\"lo\": [x, y, z], \"hi\": [x, y, z]}");
  }
}

void read_particles(const DiagnosticContext& context, SceneFields f, dem::ParticleSource& p,
                    const std::filesystem::path& base_dir) {
  if (!f.check_object({"source", "path", "count", "fcc_cells", "volume_fraction", "radius", "polydispersity",
                       "speed", "seed", "grains", "box"}))
    return;
  using Kind = dem::ParticleSource::Kind;
  const std::optional<std::string> source = f.text("source");
  if (!source) {
    if (!f.has("source"))
      f.error("source", "missing: one of lammps_data, xyzr, random_gas, fcc, list, state");
    return;
  }
  if (*source == "lammps_data")
    p.kind = Kind::lammps_data;
  else if (*source == "xyzr")
    p.kind = Kind::xyzr;
  else if (*source == "random_gas")
    p.kind = Kind::random_gas;
  else if (*source == "fcc")
    p.kind = Kind::fcc;
  else if (*source == "list")
    p.kind = Kind::listed;
  else if (*source == "state")
    p.kind = Kind::state;
  else {
    f.error("source",
            "unknown source \"" + *source + "\" (one of lammps_data, xyzr, random_gas, fcc, list, state)");
    return;
  }
  const bool from_file = p.kind == Kind::lammps_data || p.kind == Kind::xyzr || p.kind == Kind::state;
  const std::vector<std::string> file_keys{"path"};
  const std::vector<std::string> generator_keys{"volume_fraction", "radius", "polydispersity", "speed",
                                                "seed"};
  auto not_for_source = [&](const std::string& key) {
    if (f.has(key)) f.error(key, "does not apply to source \"" + *source + "\"");
  };
  if (p.kind == Kind::listed) {
    for (const auto& key : generator_keys) not_for_source(key);
    for (const char* key : {"path", "count", "fcc_cells"}) not_for_source(key);
    read_listed(context, f, p);
    return;
  }
  for (const char* key : {"grains", "box"}) not_for_source(key);
  if (from_file) {
    for (const auto& key : generator_keys) not_for_source(key);
    not_for_source("count");
    not_for_source("fcc_cells");
    if (auto path = f.text("path")) {
      std::filesystem::path resolved(*path);
      if (resolved.is_relative()) resolved = base_dir / resolved;
      p.path = resolved.lexically_normal().string();
      std::error_code ec;
      if (!std::filesystem::is_regular_file(resolved, ec))
        f.error("path",
                p.kind == Kind::state
                    ? "state file \"" + p.path +
                          "\" does not exist or is not a file (a state is what `pressrig dem SCENE.json "
                          "--out RUN.h5 --state-out STATE.h5` saves as its run ends)"
                    : "particle file \"" + p.path + "\" does not exist or is not a file");
    } else if (!f.has("path")) {
      f.error(
          "path",
          p.kind == Kind::state
              ? "missing: the state file a run saved (pressrig dem --state-out), relative to the scene file"
              : "missing: the particle file (relative to the scene file)");
    }
    return;
  }
  not_for_source("path");
  not_for_source(p.kind == Kind::fcc ? "count" : "fcc_cells");
  f.read("count", p.count);
  if (auto n = f.count("fcc_cells")) p.fcc_cells = static_cast<int>(std::min<std::uint64_t>(*n, 1u << 20));
  f.read("volume_fraction", p.volume_fraction, dims::dimensionless);
  f.read("radius", p.radius, dims::length);
  f.read("polydispersity", p.polydispersity, dims::dimensionless);
  f.read("speed", p.speed, dims::velocity);
  f.read("seed", p.seed);
  f.require("count", p.count > 0 && p.count <= max_generated_grains, "must lie in [1, 1e8]");
  f.require("fcc_cells", p.fcc_cells >= 1 && p.fcc_cells <= 292,
            "must lie in [1, 292] (4 n^3 grains, at most 1e8)");
  f.require("volume_fraction", p.volume_fraction > 0.0 && p.volume_fraction < 0.74,
            p.kind == Kind::fcc
                ? "must lie in (0, 0.74): the generated crystal's grains do not touch (they would "
                  "at pi / (3 sqrt 2) = 0.7405); a touching or compressed crystal comes from a "
                  "`list` source, or from box control"
                : "must lie in (0, 0.74) (random_gas jams near 0.38)");
  require_grain_radius(f, p.radius);
  f.require("polydispersity", p.polydispersity >= 0.0 && p.polydispersity < 1.0, "must lie in [0, 1)");
  f.require("speed", p.speed >= 0.0 && std::isfinite(p.speed), "must be >= 0 and finite");
}

// A plane's normal must lie across the periodic axes: a grain that crosses one wraps to the other end of the
// box, which for a plane with a component along that axis is behind it.
void check_plane_across_periodic_axes(SceneFields& f, const std::string& direction, const dem::Wall& w,
                                      const std::array<bool, 3>& periodic) {
  for (std::size_t k = 0; k < 3; ++k)
    if (periodic[k] && w.normal[static_cast<Eigen::Index>(k)] != 0.0)
      f.error(direction, "wall \"" + w.name + "\": its normal has a component along periodic axis " +
                             dem::axis_name(k) +
                             ", so a grain crossing that axis would land behind the wall; make the axis "
                             "bounded (/periodic)");
}

void read_walls(const DiagnosticContext& context, const json& walls, const std::array<bool, 3>& periodic,
                std::vector<dem::Wall>& out) {
  if (!walls.is_array()) {
    context.error("/walls", "expected an array of walls, got " + quoted(walls));
    return;
  }
  std::map<std::string, std::size_t> first_named;  // messages name walls, so a name must say which
  for (std::size_t k = 0; k < walls.size(); ++k) {
    SceneFields f(context, "/walls/" + std::to_string(k), walls[k]);
    if (!f.check_object({"name", "shape", "point", "normal", "axis", "radius", "velocity"})) continue;
    dem::Wall w;
    w.name = f.text("name").value_or("wall " + std::to_string(k));
    if (w.name.find_first_not_of(" \t") == std::string::npos)  // messages name walls by it
      f.error("name", "must not be empty: messages name the wall by it (leave the key out for \"wall " +
                          std::to_string(k) + "\")");
    if (const auto [at, fresh] = first_named.emplace(w.name, k); !fresh)
      context.error(f.has("name") ? f.pointer_of("name") : "/walls/" + std::to_string(k),
                    "wall name \"" + w.name + "\" is already wall " + std::to_string(at->second) +
                        "'s (messages name walls, so each needs its own; unnamed walls are \"wall K\")");
    const std::string shape = f.text("shape").value_or("plane");
    if (shape == "cylinder")
      w.shape = dem::WallShape::cylinder;
    else if (shape != "plane")
      f.error("shape", "unknown shape \"" + shape + "\" (plane or cylinder)");
    if (auto v = f.vector("point", dims::length)) w.point = *v;
    const std::string direction = w.shape == dem::WallShape::cylinder && f.has("axis") ? "axis" : "normal";
    if (direction == "axis" && f.has("normal"))
      f.error("normal", "give the cylinder's axis once (axis or normal)");
    if (w.shape == dem::WallShape::plane && f.has("axis"))
      f.error("axis", "a plane has a normal, not an axis");
    // No default direction: a wall facing the wrong way pushes every grain out of the scene.
    if (!f.has(direction))
      f.error(w.shape == dem::WallShape::cylinder ? "axis" : "normal",
              w.shape == dem::WallShape::cylinder
                  ? "missing: the cylinder's axis (a direction, e.g. [0, 0, 1]; `normal` is taken too)"
                  : "missing: the plane's normal (a direction into the grains' side, e.g. [0, 0, 1])");
    if (auto v = f.vector(direction, dims::dimensionless)) {
      if (!(v->norm() > 0.0) || !v->allFinite()) {
        f.error(direction, direction + " must be a non-zero vector");
      } else {
        w.normal = v->normalized();  // a direction: its length carries no meaning
        if (w.shape == dem::WallShape::plane) check_plane_across_periodic_axes(f, direction, w, periodic);
      }
    }
    f.read("radius", w.radius, dims::length);
    if (auto v = f.vector("velocity", dims::velocity)) w.velocity = *v;
    if (w.shape == dem::WallShape::cylinder && !f.has("radius"))
      f.error("radius", "missing: the cylinder's radius");
    f.require("radius", w.radius > 0.0 && std::isfinite(w.radius), "must be > 0 and finite");
    if (w.shape == dem::WallShape::plane) f.require("radius", false, "does not apply to a plane");
    out.push_back(w);
  }
}

// A continued scene's walls are its state's, where the saved run left them: the scene may only give some of
// them, by name, a new velocity (a piston that stops, say).
void read_wall_velocities(const DiagnosticContext& context, const json& walls,
                          std::vector<dem::WallVelocity>& out) {
  if (!walls.is_array()) {
    context.error("/walls", "expected an array of walls, got " + quoted(walls));
    return;
  }
  for (std::size_t k = 0; k < walls.size(); ++k) {
    SceneFields f(context, "/walls/" + std::to_string(k), walls[k]);
    if (!f.check_object({"name", "velocity", "shape", "point", "normal", "axis", "radius"})) continue;
    for (const char* key : {"shape", "point", "normal", "axis", "radius"})
      if (f.has(key))
        f.error(key,
                "a continued scene's walls are its state's, where the saved run left them: give only a "
                "wall's name and its new velocity");
    dem::WallVelocity given;
    if (auto name = f.text("name"))
      given.wall = *name;
    else if (!f.has("name"))
      f.error("name", "missing: the name of the state's wall to give a new velocity");
    if (auto v = f.vector("velocity", dims::velocity))
      given.velocity = *v;
    else if (!f.has("velocity"))
      f.error("velocity", "missing: the wall's new velocity");
    out.push_back(given);
  }
}

void read_periodic(const DiagnosticContext& context, const json& value, std::array<bool, 3>& periodic) {
  if (!value.is_array() || value.size() != 3 ||
      !std::all_of(value.begin(), value.end(), [](const json& x) { return x.is_boolean(); })) {
    context.error("/periodic", "expected [x, y, z] as three true/false values, got " + quoted(value));
    return;
  }
  for (std::size_t k = 0; k < 3; ++k) periodic[k] = value[k].get<bool>();
}

void read_record(SceneFields f, dem::Scene& s) {
  if (!f.check_object({"thermo_every", "trajectory_every", "tracked_ids", "contacts_every"})) return;
  f.read("thermo_every", s.thermo_every);
  f.read("trajectory_every", s.trajectory_every);
  f.read("contacts_every", s.contacts_every);
  f.require("thermo_every", s.thermo_every >= 1, "must be >= 1");
  if (const json* ids = f.raw("tracked_ids")) {
    const auto is_id = [](const json& x) {  // an integer that fits the ids' int64
      return x.is_number_integer() &&
             !(x.is_number_unsigned() &&
               x.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
    };
    if (!ids->is_array() || !std::all_of(ids->begin(), ids->end(), is_id))
      f.error("tracked_ids", "expected an array of grain ids (integers below 2^63), got " + quoted(*ids));
    else
      for (const json& id : *ids) s.tracked_ids.push_back(id.get<std::int64_t>());
    if (const auto low =
            std::find_if(s.tracked_ids.begin(), s.tracked_ids.end(), [](auto id) { return id < 1; });
        low != s.tracked_ids.end())
      f.error("tracked_ids",
              "grain ids start at 1 (as the list's places and LAMMPS's do), got " + std::to_string(*low));
    // a grain listed twice would be recorded once (rows are found by grain), not twice as the list reads
    std::vector<std::int64_t> sorted = s.tracked_ids;
    std::sort(sorted.begin(), sorted.end());
    if (const auto twice = std::adjacent_find(sorted.begin(), sorted.end()); twice != sorted.end())
      f.error("tracked_ids", "grain id " + std::to_string(*twice) + " is listed more than once");
  }
  if (!s.tracked_ids.empty() && s.trajectory_every == 0)
    f.error("tracked_ids", "trajectories are recorded only with trajectory_every >= 1");
  if (s.trajectory_every > 0 && s.tracked_ids.empty())
    f.error("trajectory_every", "needs tracked_ids (the grains whose trajectories are recorded)");
}

void read_axis(SceneFields f, dem::AxisControl& axis) {
  if (!f.check_object({"mode", "strain_rate", "target_stress"})) return;
  if (!f.has("mode")) f.error("mode", "missing: fixed, strain_rate or stress");
  const std::string mode = f.text("mode").value_or("fixed");
  if (mode == "strain_rate")
    axis.mode = dem::AxisMode::strain_rate;
  else if (mode == "stress")
    axis.mode = dem::AxisMode::stress;
  else if (mode != "fixed")
    f.error("mode", "unknown mode \"" + mode + "\" (fixed, strain_rate or stress)");
  f.read("strain_rate", axis.strain_rate, dims::frequency);
  f.read("target_stress", axis.target_stress, dims::stress);
  if (axis.mode == dem::AxisMode::stress && !f.has("target_stress"))
    f.error("target_stress", "missing: mode stress needs target_stress");
  if (axis.mode == dem::AxisMode::strain_rate && !f.has("strain_rate"))
    f.error("strain_rate", "missing: mode strain_rate needs strain_rate");
  if (axis.mode != dem::AxisMode::stress && f.has("target_stress"))
    f.error("target_stress", "applies to mode stress only");
  if (axis.mode != dem::AxisMode::strain_rate && f.has("strain_rate"))
    f.error("strain_rate", "applies to mode strain_rate only");
  f.require("strain_rate", std::isfinite(axis.strain_rate), "must be finite");
  f.require("target_stress", std::isfinite(axis.target_stress), "must be finite");
  // (a box servoed to tension grows until its grains part, and the run never meets the target)
  f.require("target_stress", !(axis.target_stress < 0.0),
            "must be >= 0 (compression is positive): grains without cohesion cannot be held in tension");
}

// An isotropic servo drives every stress axis by the one pressure: different targets could not all be met,
// and the box would never settle. Axes whose target is missing are reported as such already.
void check_isotropic_targets(const DiagnosticContext& context, const std::string& axes_pointer,
                             const json& axes, const dem::BoxControl& b) {
  std::optional<std::size_t> first;
  for (std::size_t k = 0; k < 3; ++k) {
    if (b.axes[k].mode != dem::AxisMode::stress || !axes[k].contains("target_stress")) continue;
    if (!first) {
      first = k;
    } else if (b.axes[k].target_stress != b.axes[*first].target_stress) {
      context.error(
          axes_pointer + "/" + std::to_string(k) + "/target_stress",
          "isotropic box control (/box_control/isotropic) servoes every stress axis on the pressure, "
          "so their target_stress must be equal: axis " +
              std::string(dem::axis_name(*first)) + " has " + quoted(axes[*first].at("target_stress")) +
              ", axis " + dem::axis_name(k) + " " + quoted(axes[k].at("target_stress")));
      return;
    }
  }
}

void read_box_control(const DiagnosticContext& context, SceneFields f, dem::Scene& s) {
  if (!f.check_object({"isotropic", "modulus", "time_constant", "max_strain_rate", "every", "axes"})) return;
  dem::BoxControl& b = s.box_control;
  f.read("isotropic", b.isotropic);
  f.read("modulus", b.modulus, dims::stress);
  f.read("time_constant", b.time_constant, dims::time);
  f.read("max_strain_rate", b.max_strain_rate, dims::frequency);
  f.read("every", s.box_control_every);
  f.require("modulus", b.modulus > 0.0 && std::isfinite(b.modulus), "must be > 0 and finite");
  f.require("time_constant", b.time_constant > 0.0 && std::isfinite(b.time_constant),
            "must be > 0 and finite");
  f.require("max_strain_rate", b.max_strain_rate > 0.0 && std::isfinite(b.max_strain_rate),
            "must be > 0 and finite");
  f.require("every", s.box_control_every >= 1, "must be >= 1");
  if (const json* axes = f.raw("axes")) {
    if (!axes->is_array() || axes->size() != 3) {
      f.error("axes", "expected three axis controls [x, y, z], got " + quoted(*axes));
    } else {
      for (std::size_t k = 0; k < 3; ++k)
        read_axis(SceneFields(context, f.pointer_of("axes") + "/" + std::to_string(k), (*axes)[k]),
                  b.axes[k]);
      if (b.isotropic) check_isotropic_targets(context, f.pointer_of("axes"), *axes, b);
    }
  }
  // The servo's keys act on stress axes only: given without one, they were taken in silence.
  const bool any_stress = std::any_of(b.axes.begin(), b.axes.end(), [](const dem::AxisControl& a) {
    return a.mode == dem::AxisMode::stress;
  });
  if (!any_stress)
    for (const char* key : {"modulus", "time_constant", "max_strain_rate"})
      if (f.has(key)) f.error(key, "applies to the stress servo only, and no axis has mode stress");
  if (!any_stress && b.isotropic) f.error("isotropic", "true, but no axis has mode stress");
}

void read_stability(SceneFields f, dem::Scene& s) {
  if (!f.check_object(
          {"max_overlap_fraction", "max_energy_growth", "check_energy", "check_damping", "check_every"}))
    return;
  f.read("max_overlap_fraction", s.stability.max_overlap_fraction, dims::dimensionless);
  f.read("max_energy_growth", s.stability.max_energy_growth, dims::dimensionless);
  f.read("check_energy", s.stability.check_energy);
  f.read("check_damping", s.stability.check_damping);
  f.read("check_every", s.check_every);
  f.require("max_overlap_fraction",
            s.stability.max_overlap_fraction > 0.0 && s.stability.max_overlap_fraction < 1.0,
            "must lie in (0, 1)");
  f.require("max_energy_growth",
            s.stability.max_energy_growth > 0.0 && std::isfinite(s.stability.max_energy_growth),
            "must be > 0 and finite");
  f.require("check_every", s.check_every >= 1, "must be >= 1");
}

}  // namespace

void read_scene(const DiagnosticContext& context, const json& document, const std::filesystem::path& base_dir,
                dem::Scene& s) {
  SceneFields f(context, "", document);
  if (!f.check_object({"name", "comment", "particles", "material", "wall_material", "contact", "wall_contact",
                       "drag", "walls", "periodic", "time_step", "time_step_rayleigh", "skin_radii", "steps",
                       "threads", "sort_grains", "record", "box_control", "stability"}))
    return;
  if (auto name = f.text("name")) {
    // messages begin "Scene NAME: ": an empty name made them "Scene : ..."
    if (name->find_first_not_of(" \t") == std::string::npos)
      f.error("name",
              "must not be empty: messages and the run file name the scene by it (leave the key out "
              "for \"scene\")");
    else
      s.name = *name;
  }
  if (f.has("comment")) f.text("comment");  // free text, but text
  if (const json* p = f.raw("particles"))
    read_particles(context, SceneFields(context, "/particles", *p), s.particles, base_dir);
  else
    f.error("particles", "missing: where the grains come from ({\"source\": \"random_gas\", ...})");
  if (const json* m = f.raw("material"))
    read_material(SceneFields(context, "/material", *m), s.material, false);
  s.wall_material = s.material;  // walls are of the grains' material unless the scene says otherwise
  if (const json* m = f.raw("wall_material"))
    read_material(SceneFields(context, "/wall_material", *m), s.wall_material, true);
  if (const json* c = f.raw("contact")) read_contact(SceneFields(context, "/contact", *c), s.contact);
  s.wall_contact = s.contact;
  if (const json* c = f.raw("wall_contact"))
    read_contact(SceneFields(context, "/wall_contact", *c), s.wall_contact);
  if (const json* d = f.raw("drag")) read_drag(SceneFields(context, "/drag", *d), s.drag);
  if (const json* p = f.raw("periodic")) read_periodic(context, *p, s.periodic);
  if (s.particles.kind == dem::ParticleSource::Kind::xyzr) {
    // the box of a plain table is its grains' bounding box, open on every side
    if (f.has("periodic") && (s.periodic[0] || s.periodic[1] || s.periodic[2]))
      f.error("periodic",
              "an xyzr packing has no periodic box (its box is the grains' bounding box); "
              "give the grains as lammps_data for a periodic one");
    s.periodic = {false, false, false};
  }
  const bool continued = s.particles.kind == dem::ParticleSource::Kind::state;
  if (continued && f.has("periodic"))
    f.error("periodic", "a continued scene's box is its state's, periodic axes included");
  if (const json* w = f.raw("walls")) {
    if (continued)
      read_wall_velocities(context, *w, s.particles.wall_velocities);
    else
      read_walls(context, *w, s.periodic, s.walls);
  }
  if (f.has("time_step") && f.has("time_step_rayleigh"))
    f.error("time_step_rayleigh", "give either time_step or time_step_rayleigh, not both");
  f.read("time_step", s.time_step, dims::time);
  f.read("time_step_rayleigh", s.time_step_rayleigh, dims::dimensionless);
  f.require("time_step", s.time_step > 0.0 && std::isfinite(s.time_step), "must be > 0 and finite");
  f.require("time_step_rayleigh",
            s.time_step_rayleigh > 0.0 && s.time_step_rayleigh <= max_time_step_rayleigh,
            "must lie in (0, 1] (stability limit: dt <= the grains' shortest t_R)");
  f.read("skin_radii", s.skin_radii, dims::dimensionless);
  f.require("skin_radii", s.skin_radii > 0.0 && std::isfinite(s.skin_radii), "must be > 0 and finite");
  f.read("steps", s.steps);
  if (auto t = f.count("threads")) {
    s.threads = static_cast<int>(std::min<std::uint64_t>(*t, 1024));
    f.require("threads", *t >= 1 && *t <= 1024, "must lie in [1, 1024]");
  }
  f.read("sort_grains", s.sort_grains);
  if (const json* r = f.raw("record")) read_record(SceneFields(context, "/record", *r), s);
  if (const json* b = f.raw("box_control"))
    read_box_control(context, SceneFields(context, "/box_control", *b), s);
  if (const json* st = f.raw("stability")) read_stability(SceneFields(context, "/stability", *st), s);
  for (std::size_t k = 0; k < 3 && !continued; ++k)  // a state's box is checked when the state is read
    if (s.box_control.axes[k].mode != dem::AxisMode::fixed && !s.periodic[k])
      context.error("/box_control/axes/" + std::to_string(k),
                    "box control needs a periodic axis (see /periodic)");
}

}  // namespace pressrig::dem_scene
