#include "sim/dem/packing_reader.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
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

// Three image flags ("ix iy iz"), each an integer within +-2^24 (far from overflowing the wrap counters).
bool parse_images(const std::vector<std::string>& tokens, std::array<std::int32_t, 3>& image) {
  for (std::size_t k = 0; k < 3; ++k) {
    std::size_t used = 0;
    long long value = 0;
    try {
      value = std::stoll(tokens[k], &used);
    } catch (const std::exception&) {
      return false;
    }
    if (used != tokens[k].size() || value < -(1LL << 24) || value > (1LL << 24)) return false;
    image[k] = static_cast<std::int32_t>(value);
  }
  return true;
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
  std::size_t bound_lines[3] = {0, 0, 0};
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
        if (!std::isfinite(packing.box.lo[k]) || !std::isfinite(packing.box.hi[k]) ||
            !(packing.box.hi[k] > packing.box.lo[k]))
          fail(source, line_no, std::string(bound_names[k]) + ": the upper bound must exceed the lower");
        have_bounds[k] = true;
        bound_lines[k] = line_no;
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
    std::size_t line;
  };
  struct VelocityRow {
    std::int64_t id;
    Vec3 v, w;
    std::size_t line;
  };
  std::vector<Row> rows;
  std::vector<VelocityRow> velocities;
  const Vec3 length = packing.box.length();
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
        r.line = line_no;
        int type = 0;
        fields >> r.id >> type >> r.diameter >> r.density >> r.x.x() >> r.x.y() >> r.x.z();
        if (!fields) fail(source, line_no, "expected: id type diameter density x y z [ix iy iz]");
        std::vector<std::string> rest;
        for (std::string token; fields >> token;) rest.push_back(token);
        if (!rest.empty() && !(rest.size() == 3 && parse_images(rest, r.image)))
          fail(source, line_no,
               "expected: id type diameter density x y z [ix iy iz] (7 columns, or 10 with three integer "
               "image flags)");
        if (r.id < 1) fail(source, line_no, "atom ids must be positive integers");
        if (!(r.diameter > 0.0) || !(r.density > 0.0) || !std::isfinite(r.diameter) ||
            !std::isfinite(r.density))
          fail(source, line_no, "diameter and density must be > 0 and finite");
        for (int k = 0; k < 3; ++k)
          // LAMMPS keeps atoms in the box (write_data wraps them); one box length of slack, not more, so that
          // the periodic wrap stays far from integer overflow
          if (!(r.x[k] >= packing.box.lo[k] - length[k] && r.x[k] <= packing.box.hi[k] + length[k]))
            fail(source, line_no,
                 "atom " + std::to_string(r.id) + " lies more than one box length outside " + bound_names[k] +
                     " (line " + std::to_string(bound_lines[k]) + ")");
        rows.push_back(r);
      } else if (is_velocities) {
        VelocityRow r{};
        r.line = line_no;
        fields >> r.id >> r.v.x() >> r.v.y() >> r.v.z() >> r.w.x() >> r.w.y() >> r.w.z();
        std::string extra;
        if (!fields || (fields >> extra)) fail(source, line_no, "expected: id vx vy vz wx wy wz");
        if (!r.v.allFinite() || !r.w.allFinite()) fail(source, line_no, "velocities must be finite");
        velocities.push_back(r);
      }
    }
    section = next_section;
  }
  if (static_cast<long long>(rows.size()) != declared_atoms)
    fail(source, line_no,
         "header declares " + std::to_string(declared_atoms) + " atoms, Atoms section has " +
             std::to_string(rows.size()));
  {
    std::vector<std::pair<std::int64_t, std::size_t>> by_id;
    for (const Row& r : rows) by_id.push_back({r.id, r.line});
    std::sort(by_id.begin(), by_id.end());
    for (std::size_t n = 1; n < by_id.size(); ++n)
      if (by_id[n].first == by_id[n - 1].first)
        fail(source, by_id[n].second,
             "atom id " + std::to_string(by_id[n].first) + " is used twice (also on line " +
                 std::to_string(by_id[n - 1].second) + ")");
  }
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
    for (const VelocityRow& r : velocities) {
      auto it = std::lower_bound(index.begin(), index.end(), std::make_pair(r.id, std::size_t{0}));
      if (it == index.end() || it->first != r.id)
        fail(source, r.line, "velocity for unknown atom " + std::to_string(r.id));
      packing.particles.velocity[it->second] = r.v;
      packing.particles.angular_velocity[it->second] = r.w;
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
    if (!(r > 0.0) || !std::isfinite(r)) fail(source, line_no, "radius must be > 0 and finite");
    if (!x.allFinite()) fail(source, line_no, "x y z must be finite");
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
