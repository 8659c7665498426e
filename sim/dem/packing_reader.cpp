#include "sim/dem/packing_reader.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <span>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "sim/dem/text_lines.hpp"

namespace pressrig::dem {

namespace {

constexpr long long max_reserved_atoms = 1LL << 21;

// The section keyword ("Atoms", "Velocities", "Pair Coeffs", ...) a LAMMPS data file's line starts, or ""
// when its first word does not start with a letter (a number line). Not necessarily a section LAMMPS knows:
// see known_section.
std::string section_keyword(std::string_view body) {
  std::string_view keyword, second;
  LineFields fields(body);
  if (!fields.next(keyword) || !std::isalpha(static_cast<unsigned char>(keyword.front()))) return {};
  if (fields.next(second) && second == "Coeffs") return std::string(keyword) + " Coeffs";
  std::string_view third;
  if (second == "Type" && fields.next(third) && third == "Labels")  // "Atom Type Labels" (LAMMPS 2022 on)
    return std::string(keyword) + " Type Labels";
  return std::string(keyword);
}

// The sections LAMMPS's read_data knows (but for those a fix defines). Any other word starting a line is
// a stray line, not a section: inside the Atoms section it had ended the section there, and the file was
// refused only for its atom count, at its last line.
bool known_section(const std::string& keyword) {
  static constexpr std::string_view known[] = {"Atoms",
                                               "Velocities",
                                               "Masses",
                                               "Ellipsoids",
                                               "Lines",
                                               "Triangles",
                                               "Bodies",
                                               "Bonds",
                                               "Angles",
                                               "Dihedrals",
                                               "Impropers",
                                               "Pair Coeffs",
                                               "PairIJ Coeffs",
                                               "Bond Coeffs",
                                               "Angle Coeffs",
                                               "Dihedral Coeffs",
                                               "Improper Coeffs",
                                               "BondBond Coeffs",
                                               "BondAngle Coeffs",
                                               "MiddleBondTorsion Coeffs",
                                               "EndBondTorsion Coeffs",
                                               "AngleTorsion Coeffs",
                                               "AngleAngleTorsion Coeffs",
                                               "BondBond13 Coeffs",
                                               "AngleAngle Coeffs",
                                               "Atom Type Labels",
                                               "Bond Type Labels",
                                               "Angle Type Labels",
                                               "Dihedral Type Labels",
                                               "Improper Type Labels"};
  return std::find(std::begin(known), std::end(known), keyword) != std::end(known);
}

// Three image flags ("ix iy iz"), each an integer within +-2^24 (far from overflowing the wrap counters).
bool parse_images(LineFields& fields, std::array<std::int32_t, 3>& image) {
  for (std::size_t k = 0; k < 3; ++k) {
    std::int64_t value = 0;
    if (!fields.next(value) || value < -(1LL << 24) || value > (1LL << 24)) return false;
    image[k] = static_cast<std::int32_t>(value);
  }
  return true;
}

std::vector<std::string_view> words_of(std::string_view body) {
  std::vector<std::string_view> words;
  LineFields fields(body);
  for (std::string_view word; fields.next(word);) words.push_back(word);
  return words;
}

// Where the words of a header keyword ("xlo", "xhi") start among a line's words, one after the other, or
// npos: LAMMPS reads them with any whitespace between, as it reads the numbers.
std::size_t keyword_at(const std::vector<std::string_view>& words,
                       std::span<const std::string_view> keyword) {
  for (std::size_t at = 0; at + keyword.size() <= words.size(); ++at)
    if (std::equal(keyword.begin(), keyword.end(), words.begin() + static_cast<std::ptrdiff_t>(at)))
      return at;
  return std::string_view::npos;
}

// The numbers of a header line "v1 ... vN KEYWORD": exactly N before the keyword at `at`, nothing after it.
bool header_numbers(const std::vector<std::string_view>& words, std::size_t at, std::size_t keyword_size,
                    std::initializer_list<double*> values) {
  if (at != values.size() || at + keyword_size != words.size()) return false;
  std::size_t k = 0;
  for (double* value : values) {
    LineFields field(words[k++]);
    if (!field.next(*value)) return false;
  }
  return true;
}

// "N atoms": N a non-negative integer.
std::int64_t read_atom_count(const LineReader& lines, const std::vector<std::string_view>& words,
                             std::size_t at) {
  std::int64_t count = -1;
  LineFields fields(words.front());
  if (at != 1 || words.size() != 2 || !fields.next(count) || count < 0)
    lines.fail("bad atom count: expected `N atoms`");
  return count;
}

// "N atom types": N a positive integer.
std::int64_t read_atom_types(const LineReader& lines, const std::vector<std::string_view>& words,
                             std::size_t at) {
  std::int64_t count = 0;
  LineFields fields(words.front());
  if (at != 1 || words.size() != 3 || !fields.next(count) || count < 1)
    lines.fail("bad atom type count: expected `N atom types`, N at least 1");
  return count;
}

// "lo hi xlo xhi" (and y, z): finite bounds, the upper above the lower.
void read_bounds(const LineReader& lines, const std::vector<std::string_view>& words, std::size_t at,
                 const std::string& name, double& lo, double& hi) {
  if (!header_numbers(words, at, 2, {&lo, &hi}))
    lines.fail("bad " + name + " line: expected `lo hi " + name + "`");
  if (!std::isfinite(lo) || !std::isfinite(hi)) lines.fail(name + ": the bounds must be finite numbers");
  if (!(hi > lo)) lines.fail(name + ": the upper bound must exceed the lower");
}

// "xy xz yz" tilts: an orthogonal box may state them as zeros (write_data does for a box once triclinic).
void check_orthogonal(const LineReader& lines, const std::vector<std::string_view>& words, std::size_t at) {
  double xy = 0.0, xz = 0.0, yz = 0.0;
  if (!header_numbers(words, at, 3, {&xy, &xz, &yz}))
    lines.fail("bad xy xz yz line: expected `xy xz yz xy xz yz`");
  if (xy != 0.0 || xz != 0.0 || yz != 0.0)
    lines.fail("triclinic boxes are not supported (the tilts xy xz yz must be 0)");
}

std::ifstream open(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("packing reader: cannot open " + path);
  return in;
}

}  // namespace

Packing read_lammps_data(std::istream& in, const std::string& source) {
  Packing packing;
  LineReader lines(in, source);
  long long declared_atoms = -1;
  std::int64_t declared_types = 0;  // 0: no "N atom types" line, and any positive type is read
  std::size_t atoms_line = 0, types_line = 0;
  bool have_bounds[3] = {false, false, false};
  std::size_t bound_lines[3] = {0, 0, 0};
  const char* bound_names[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};

  // Header: counts and box, up to the first section keyword. Its lines are told apart by their keyword's
  // words, whatever the whitespace between them (LAMMPS's own reading).
  constexpr std::size_t npos = std::string_view::npos;
  constexpr std::string_view bound_words[3][2] = {{"xlo", "xhi"}, {"ylo", "yhi"}, {"zlo", "zhi"}};
  constexpr std::string_view tilt_words[3] = {"xy", "xz", "yz"};
  constexpr std::string_view atoms_word[1] = {"atoms"};
  constexpr std::string_view types_words[2] = {"atom", "types"};
  std::string_view body;
  lines.next_line(body);  // first line is a title
  std::string section;
  while (lines.next_body(body)) {
    const std::vector<std::string_view> words = words_of(body);
    int axis = -1;
    std::size_t at = npos;
    for (int k = 0; k < 3 && axis < 0; ++k)
      if ((at = keyword_at(words, bound_words[k])) != npos) axis = k;
    const std::size_t tilts_at = keyword_at(words, tilt_words);
    const std::size_t atoms_at = keyword_at(words, atoms_word);
    const std::size_t types_at = keyword_at(words, types_words);
    // a bounds line whose first number is damaged ("nan 0.001 xlo xhi") starts with a letter, like a
    // section keyword: it is still a bounds line
    if (axis < 0 && tilts_at == npos && atoms_at == npos && types_at == npos) section = section_keyword(body);
    if (!section.empty()) break;
    if (atoms_at != npos) {
      declared_atoms = read_atom_count(lines, words, atoms_at);
      atoms_line = lines.line_number();
    } else if (types_at != npos) {
      declared_types = read_atom_types(lines, words, types_at);
      types_line = lines.line_number();
    } else if (axis >= 0) {
      read_bounds(lines, words, at, bound_names[axis], packing.box.lo[axis], packing.box.hi[axis]);
      have_bounds[axis] = true;
      bound_lines[axis] = lines.line_number();
    } else if (tilts_at != npos) {
      check_orthogonal(lines, words, tilts_at);
    }
    // other count lines (bonds, ...) are irrelevant to spheres
  }
  // where the header ends: before the first section, or at the end of a file without one
  const std::size_t header_end = section.empty() ? lines.line_number() : lines.line_number() - 1;
  const std::string header = " in the header (lines 1-" + std::to_string(header_end) + ")";
  for (int k = 0; k < 3; ++k)
    if (!have_bounds[k])
      lines.fail_at(header_end, std::string("missing ") + bound_names[k] + " line" + header);
  if (declared_atoms < 0) lines.fail_at(header_end, "missing atom count (`N atoms`)" + header);
  packing.box.periodic = {true, true, true};

  // Sections: read Atoms (must be `# sphere`), optionally Velocities; skip the others.
  struct VelocityRow {
    std::int64_t id;
    Vec3 v, w;
    std::size_t line;
  };
  std::vector<std::size_t> atom_lines;  // each grain's line, for the messages
  // Room for the declared atoms, up to two million: a damaged header may declare more than its file holds
  // (the count is checked at the end), and larger files still grow as they are read.
  const auto expected = static_cast<std::size_t>(std::min(declared_atoms, max_reserved_atoms));
  packing.particles.reserve(expected);
  atom_lines.reserve(expected);
  std::vector<VelocityRow> velocities;
  std::size_t velocities_line = 0;                                 // its header's; 0: no Velocities section
  std::vector<std::pair<std::string, std::size_t>> sections_seen;  // (keyword, its line)
  const std::string declared = "header declares " + std::to_string(declared_atoms) + " atoms (line " +
                               std::to_string(atoms_line) + ")";
  const Vec3 length = packing.box.length();
  while (!section.empty()) {
    // As LAMMPS's read_data, which reads a section a fix defines only when its command names that fix: a
    // misspelt `Velocity` section had been skipped, and every grain started at rest.
    if (!known_section(section))
      lines.fail("'" + section.substr(0, 40) + "' is not a LAMMPS data file section (nor a header line)");
    // LAMMPS refuses a section given twice; read twice, a second Atoms section would add its grains to the
    // first's and a second Velocities section would be checked against them as one
    for (const auto& [seen, line] : sections_seen)
      if (seen == section)
        lines.fail("the " + section + " section appears twice (also on line " + std::to_string(line) + ")");
    sections_seen.push_back({section, lines.line_number()});
    const bool is_atoms = section == "Atoms";
    if (is_atoms && lines.line().find("sphere") == std::string_view::npos)
      lines.fail("Atoms section must be `Atoms # sphere`");
    const bool is_velocities = section == "Velocities";
    if (is_velocities) velocities_line = lines.line_number();
    std::string next_section;
    while (lines.next_body(body)) {
      next_section = section_keyword(body);
      // a word no section starts with, inside the Atoms or Velocities section: that line is wrong, not the
      // section's count at the end of the file
      if (!next_section.empty() && (is_atoms || is_velocities) && !known_section(next_section))
        lines.fail(
            "expected: " +
            std::string(is_atoms ? "id type diameter density x y z [ix iy iz]" : "id vx vy vz wx wy wz") +
            " ('" + next_section.substr(0, 40) + "' starts no LAMMPS section)");
      if (!next_section.empty()) break;
      LineFields fields(body);
      if (is_atoms) {
        std::int64_t id = 0, type = 0;
        double diameter = 0.0, density = 0.0;
        Vec3 x;
        std::array<std::int32_t, 3> image{0, 0, 0};
        if (!(fields.next(id) && fields.next(type) && fields.next(diameter) && fields.next(density) &&
              fields.next(x.x()) && fields.next(x.y()) && fields.next(x.z())))
          lines.fail("expected: id type diameter density x y z [ix iy iz]");
        if (!fields.empty() && !(parse_images(fields, image) && fields.empty()))
          lines.fail(
              "expected: id type diameter density x y z [ix iy iz] (7 columns, or 10 with three integer "
              "image flags)");
        if (id < 1) lines.fail("atom ids must be positive integers");
        if (type < 1) lines.fail("atom " + std::to_string(id) + ": atom types must be positive integers");
        if (declared_types > 0 && type > declared_types)
          lines.fail("atom " + std::to_string(id) + " has type " + std::to_string(type) +
                     ", but the header (line " + std::to_string(types_line) + ") declares " +
                     std::to_string(declared_types) + (declared_types == 1 ? " atom type" : " atom types"));
        if (!(diameter > 0.0) || !(density > 0.0) || !std::isfinite(diameter) || !std::isfinite(density))
          lines.fail("diameter and density must be > 0 and finite");
        if (!x.allFinite())
          lines.fail("atom " + std::to_string(id) + ": its position is not a finite number");
        for (int k = 0; k < 3; ++k)
          // LAMMPS keeps atoms in the box (write_data wraps them); one box length of slack, not more, so that
          // the periodic wrap stays far from integer overflow
          if (!(x[k] >= packing.box.lo[k] - length[k] && x[k] <= packing.box.hi[k] + length[k]))
            lines.fail("atom " + std::to_string(id) + " lies more than one box length outside " +
                       bound_names[k] + " (line " + std::to_string(bound_lines[k]) + ")");
        // in the file's order of atoms (write_data order), so a run is reproducible from the file alone
        const std::size_t i =
            packing.particles.add(x, 0.5 * diameter, density, Vec3::Zero(), Vec3::Zero(), id);
        packing.particles.image[i] = image;
        atom_lines.push_back(lines.line_number());
      } else if (is_velocities) {
        VelocityRow r{};
        r.line = lines.line_number();
        if (!(fields.next(r.id) && fields.next(r.v.x()) && fields.next(r.v.y()) && fields.next(r.v.z()) &&
              fields.next(r.w.x()) && fields.next(r.w.y()) && fields.next(r.w.z()) && fields.empty()))
          lines.fail("expected: id vx vy vz wx wy wz");
        if (!r.v.allFinite() || !r.w.allFinite()) lines.fail("velocities must be finite");
        velocities.push_back(r);
      }
    }
    section = next_section;
  }
  const std::vector<std::int64_t>& ids = packing.particles.id;
  std::size_t atoms_section_line = 0;
  for (const auto& [seen, line] : sections_seen)
    if (seen == "Atoms") atoms_section_line = line;
  if (static_cast<long long>(ids.size()) != declared_atoms)
    lines.fail_at(atoms_section_line ? atoms_section_line : lines.line_number(),
                  declared + (atoms_section_line ? ", Atoms section has " + std::to_string(ids.size())
                                                 : ", and the file has no Atoms section"));
  // A Velocities section gives every atom's (write_data writes one line per atom): one cut short, or with
  // no lines, had been read as given, and the atoms it left out started at rest.
  if (velocities_line != 0 && static_cast<long long>(velocities.size()) != declared_atoms)
    lines.fail_at(velocities_line,
                  declared + ", Velocities section has " + std::to_string(velocities.size()));
  std::vector<std::pair<std::int64_t, std::size_t>> by_id;  // (id, grain), sorted
  by_id.reserve(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) by_id.push_back({ids[i], i});
  std::sort(by_id.begin(), by_id.end());
  for (std::size_t n = 1; n < by_id.size(); ++n)
    if (by_id[n].first == by_id[n - 1].first)
      lines.fail_at(atom_lines[by_id[n].second], "atom id " + std::to_string(by_id[n].first) +
                                                     " is used twice (also on line " +
                                                     std::to_string(atom_lines[by_id[n - 1].second]) + ")");
  std::vector<std::size_t> velocity_line(ids.size(), 0);  // 0: none given yet
  for (const VelocityRow& r : velocities) {
    auto it = std::lower_bound(by_id.begin(), by_id.end(), std::make_pair(r.id, std::size_t{0}));
    if (it == by_id.end() || it->first != r.id)
      lines.fail_at(r.line, "velocity for unknown atom " + std::to_string(r.id));
    if (const std::size_t earlier = velocity_line[it->second]; earlier != 0)
      lines.fail_at(r.line, "velocity for atom " + std::to_string(r.id) + " given twice (also on line " +
                                std::to_string(earlier) + ")");
    velocity_line[it->second] = r.line;
    packing.particles.velocity[it->second] = r.v;
    packing.particles.angular_velocity[it->second] = r.w;
  }
  return packing;
}

Packing read_lammps_data_file(const std::string& path) {
  auto in = open(path);
  return read_lammps_data(in, path);
}

Packing read_xyzr(std::istream& in, const std::string& source, double density) {
  Packing packing;
  LineReader lines(in, source);
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  std::string_view body;
  while (lines.next_body(body)) {
    LineFields fields(body);
    Vec3 x;
    double r = 0.0;
    if (!(fields.next(x.x()) && fields.next(x.y()) && fields.next(x.z()) && fields.next(r)))
      lines.fail("expected: x y z r");
    std::string_view extra;
    if (fields.next(extra)) lines.fail("unexpected extra column '" + std::string(extra.substr(0, 40)) + "'");
    if (!(r > 0.0) || !std::isfinite(r)) lines.fail("radius must be > 0 and finite");
    if (!x.allFinite()) lines.fail("x y z must be finite");
    packing.particles.add(x, r, density);
    lo = lo.cwiseMin(x - Vec3::Constant(r));
    hi = hi.cwiseMax(x + Vec3::Constant(r));
  }
  if (packing.particles.size() == 0)
    lines.fail_at(0, "no grains (" + std::to_string(lines.line_number()) + " line(s) of comments or blanks)");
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
