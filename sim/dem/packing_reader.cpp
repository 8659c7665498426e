#include "sim/dem/packing_reader.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pressrig::dem {

namespace {

[[noreturn]] void fail(const std::string& source, std::size_t line, const std::string& what) {
  throw std::runtime_error("packing reader: " + source + ":" + std::to_string(line) + ": " + what);
}

std::string strip_comment(const std::string& line) {
  const auto hash = line.find('#');
  return hash == std::string::npos ? line : line.substr(0, hash);
}

bool blank(const std::string& s) {
  return s.find_first_not_of(" \t\r") == std::string::npos;
}

// The next line with content, comment stripped, into `body` (`line` keeps the raw text); false at the end.
bool next_body(std::istream& in, std::string& line, std::size_t& line_no, std::string& body) {
  while (std::getline(in, line)) {
    ++line_no;
    body = strip_comment(line);
    if (!blank(body)) return true;
  }
  return false;
}

// A LAMMPS data file's section keyword ("Atoms", "Velocities", ...) when the line starts one, else "".
std::string section_keyword(const std::string& body) {
  if (!std::isalpha(static_cast<unsigned char>(body[body.find_first_not_of(" \t")]))) return "";
  std::string keyword;
  std::istringstream(body) >> keyword;
  return keyword;
}

std::ifstream open(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("packing reader: cannot open " + path);
  return in;
}

}  // namespace

Packing read_lammps_data(std::istream& in, const std::string& source) {
  Packing packing;
  std::string line;
  std::size_t line_no = 0;
  long long declared_atoms = -1;
  bool have_bounds[3] = {false, false, false};
  const char* bound_names[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};

  // Header: counts and box, up to the first section keyword.
  std::getline(in, line);  // first line is a title
  ++line_no;
  std::string section, body;
  while (next_body(in, line, line_no, body)) {
    section = section_keyword(body);
    if (!section.empty()) break;
    std::istringstream fields(body);
    if (body.find("atoms") != std::string::npos && body.find("atom types") == std::string::npos) {
      fields >> declared_atoms;
      if (!fields || declared_atoms < 0) fail(source, line_no, "bad atom count");
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      if (body.find(bound_names[k]) != std::string::npos) {
        fields >> packing.box.lo[k] >> packing.box.hi[k];
        if (!fields) fail(source, line_no, std::string("bad ") + bound_names[k] + " line");
        have_bounds[k] = true;
      }
    }
    if (body.find("xy xz yz") != std::string::npos)
      fail(source, line_no, "triclinic boxes are not supported");
    // other count lines (atom types, bonds, ...) are irrelevant to spheres
  }
  for (int k = 0; k < 3; ++k)
    if (!have_bounds[k]) fail(source, line_no, std::string("missing ") + bound_names[k] + " line");
  if (declared_atoms < 0) fail(source, line_no, "missing atom count");
  packing.box.periodic = {true, true, true};

  // Sections: read Atoms (must be `# sphere`), optionally Velocities; skip the others.
  struct Row {
    std::int64_t id;
    double diameter, density;
    Vec3 x;
    std::array<std::int32_t, 3> image;
  };
  std::vector<Row> rows;
  std::vector<std::pair<std::int64_t, std::pair<Vec3, Vec3>>> velocities;
  while (!section.empty()) {
    const bool is_atoms = section == "Atoms";
    if (is_atoms && line.find("sphere") == std::string::npos)
      fail(source, line_no, "Atoms section must be `Atoms # sphere`");
    const bool is_velocities = section == "Velocities";
    std::string next_section;
    while (next_body(in, line, line_no, body)) {
      next_section = section_keyword(body);
      if (!next_section.empty()) break;
      std::istringstream fields(body);
      if (is_atoms) {
        Row r{};
        int type = 0;
        fields >> r.id >> type >> r.diameter >> r.density >> r.x.x() >> r.x.y() >> r.x.z();
        if (!fields) fail(source, line_no, "expected: id type diameter density x y z [ix iy iz]");
        if (!(fields >> r.image[0] >> r.image[1] >> r.image[2])) r.image = {0, 0, 0};
        if (!(r.diameter > 0.0) || !(r.density > 0.0))
          fail(source, line_no, "diameter and density must be > 0");
        rows.push_back(r);
      } else if (is_velocities) {
        std::int64_t id = 0;
        Vec3 v, w;
        fields >> id >> v.x() >> v.y() >> v.z() >> w.x() >> w.y() >> w.z();
        if (!fields) fail(source, line_no, "expected: id vx vy vz wx wy wz");
        velocities.push_back({id, {v, w}});
      }
    }
    section = next_section;
  }
  if (static_cast<long long>(rows.size()) != declared_atoms)
    fail(source, line_no,
         "header declares " + std::to_string(declared_atoms) + " atoms, Atoms section has " +
             std::to_string(rows.size()));
  // Keep the file's order of atoms (write_data order), so a run is reproducible from the file alone.
  for (const Row& r : rows) {
    const std::size_t i =
        packing.particles.add(r.x, 0.5 * r.diameter, r.density, Vec3::Zero(), Vec3::Zero(), r.id);
    packing.particles.image[i] = r.image;
  }
  if (!velocities.empty()) {
    std::vector<std::pair<std::int64_t, std::size_t>> index;
    for (std::size_t i = 0; i < rows.size(); ++i) index.push_back({rows[i].id, i});
    std::sort(index.begin(), index.end());
    for (const auto& [id, vw] : velocities) {
      auto it = std::lower_bound(index.begin(), index.end(), std::make_pair(id, std::size_t{0}));
      if (it == index.end() || it->first != id)
        fail(source, line_no, "velocity for unknown atom " + std::to_string(id));
      packing.particles.velocity[it->second] = vw.first;
      packing.particles.angular_velocity[it->second] = vw.second;
    }
  }
  return packing;
}

Packing read_lammps_data_file(const std::string& path) {
  auto in = open(path);
  return read_lammps_data(in, path);
}

Packing read_xyzr(std::istream& in, const std::string& source, double density) {
  Packing packing;
  std::string line;
  std::size_t line_no = 0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  std::string body;
  while (next_body(in, line, line_no, body)) {
    std::istringstream fields(body);
    Vec3 x;
    double r = 0.0;
    fields >> x.x() >> x.y() >> x.z() >> r;
    if (!fields) fail(source, line_no, "expected: x y z r");
    std::string extra;
    if (fields >> extra) fail(source, line_no, "unexpected extra column '" + extra + "'");
    if (!(r > 0.0)) fail(source, line_no, "radius must be > 0");
    packing.particles.add(x, r, density);
    lo = lo.cwiseMin(x - Vec3::Constant(r));
    hi = hi.cwiseMax(x + Vec3::Constant(r));
  }
  if (packing.particles.size() == 0) fail(source, line_no, "no grains");
  packing.box.lo = lo;
  packing.box.hi = hi;
  packing.box.periodic = {false, false, false};
  return packing;
}

Packing read_xyzr_file(const std::string& path, double density) {
  auto in = open(path);
  return read_xyzr(in, path, density);
}

}  // namespace pressrig::dem
