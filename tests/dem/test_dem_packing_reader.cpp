// Packing readers: LAMMPS `Atoms # sphere` data files and plain x y z r tables.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>

#include "sim/dem/packing_reader.hpp"
#include "sim/dem/text_lines.hpp"

namespace pressrig::dem {
namespace {

// What reading `text` as the LAMMPS data file "bad.data" throws, or "no error".
std::string message(const std::string& text) {
  std::istringstream in(text);
  try {
    read_lammps_data(in, "bad.data");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(PackingReader, ReadsTheLammpsBenchPacking) {
  const Packing p = read_lammps_data_file(std::string(PRESSRIG_LAMMPS_BENCH_DIR) + "/packed.data");
  ASSERT_EQ(p.particles.size(), 4000u);
  EXPECT_DOUBLE_EQ(p.box.lo.x(), 3.0945908203901945e-05);
  EXPECT_DOUBLE_EQ(p.box.hi.z(), 0.0030761046365102743);
  EXPECT_TRUE(p.box.periodic[0] && p.box.periodic[1] && p.box.periodic[2]);
  // first atom line: 410 1 0.00019135278940200808 2500 0.0008943036383509857 ...
  EXPECT_EQ(p.particles.id[0], 410);
  EXPECT_DOUBLE_EQ(p.particles.radius[0], 0.5 * 0.00019135278940200808);
  EXPECT_DOUBLE_EQ(p.particles.position[0].x(), 0.0008943036383509857);
  double r_min = 1.0, r_max = 0.0;
  for (double r : p.particles.radius) {
    r_min = std::min(r_min, r);
    r_max = std::max(r_max, r);
  }
  EXPECT_GT(r_min, 0.95e-4 * 0.999);
  EXPECT_LT(r_max, 1.05e-4 * 1.001);
}

TEST(PackingReader, ReadsImagesAndVelocities) {
  std::istringstream in(
      "title\n\n2 atoms\n1 atom types\n0 1 xlo xhi\n0 2 ylo yhi\n0 3 zlo zhi\n\nAtoms # sphere\n\n"
      "7 1 0.2 1000 0.5 0.5 0.5 1 0 -1\n9 1 0.4 2000 0.2 1.5 2.5\n\nVelocities\n\n9 1 2 3 4 5 6\n7 0 0 0 0 0 "
      "0\n");
  const Packing p = read_lammps_data(in, "inline");
  ASSERT_EQ(p.particles.size(), 2u);
  EXPECT_EQ(p.particles.image[0][0], 1);
  EXPECT_EQ(p.particles.image[0][2], -1);
  EXPECT_EQ(p.particles.velocity[1], Vec3(1, 2, 3));
  EXPECT_EQ(p.particles.angular_velocity[1], Vec3(4, 5, 6));
  EXPECT_NEAR(p.particles.mass[1], 2000 * 4.0 / 3.0 * std::numbers::pi * 0.008, 1e-12);
  EXPECT_DOUBLE_EQ(p.box.hi.y(), 2.0);
}

TEST(PackingReader, MalformedLammpsFilesNameTheLine) {
  const std::string head = "t\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n";
  EXPECT_NE(message(head + "Atoms # atomic\n\n1 1 0.5 0.5 0.5\n").find("bad.data:8"), std::string::npos);
  EXPECT_NE(message(head + "Atoms # sphere\n\n1 1 0.1 x 0.5 0.5 0.5\n").find("bad.data:10"),
            std::string::npos);
  EXPECT_NE(message(head + "Atoms # sphere\n\n").find("declares 1 atoms"), std::string::npos);
  EXPECT_NE(message("t\n\n1 atoms\n0 1 xlo xhi\n\nAtoms # sphere\n").find("missing ylo yhi"),
            std::string::npos);
  EXPECT_NE(message(head + "Atoms # sphere\n\n1 1 -0.1 2 0.5 0.5 0.5\n").find("must be > 0"),
            std::string::npos);
}

// A file that would run wrong or overflow later (a grain counted twice, a grain 1e12 box lengths away whose
// wrap overflows the image counters, an empty box) is refused here, at the line that says so.
TEST(PackingReader, LammpsFilesThatCannotRunAreRefusedAtTheirLine) {
  auto says = [&](const std::string& text, const std::string& where, const std::string& what) {
    const std::string m = message(text);
    EXPECT_NE(m.find(where), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
  };
  const std::string head2 = "t\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n";
  const std::string first = "1 1 0.1 2 0.5 0.5 0.5\n";
  says(head2 + first + "1 1 0.1 2 0.2 0.2 0.2\n", "bad.data:11", "atom id 1 is used twice (also on line 10)");
  says(head2 + first + "2 1 0.1 2 1e12 0.2 0.2\n", "bad.data:11", "more than one box length outside xlo xhi");
  says(head2 + first + "-2 1 0.1 2 0.2 0.2 0.2\n", "bad.data:11", "positive");
  says(head2 + first + "2 1 0.1 2 0.2 0.2 0.2 1 0\n", "bad.data:11", "three integer image flags");
  says(head2 + first + "2 1 0.1 2 0.2 0.2 0.2 0 0 0 junk\n", "bad.data:11",
       "10 with three integer image flags");
  says(head2 + first + "2 1 0.1 2 0.2 0.2 0.2 0 0 99999999999\n", "bad.data:11", "image flags");
  says("t\n\n1 atoms\n0 1 xlo xhi\n1 1 ylo yhi\n0 1 zlo zhi\n", "bad.data:5",
       "ylo yhi: the upper bound must exceed");
  // a bounds line starting with a letter, like a section's, was taken for one: "missing xlo xhi line"
  says("t\n\n1 atoms\nnan 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n", "bad.data:4",
       "xlo xhi: the bounds must be finite numbers");
  says(head2 + first + "2 1 0.1 2 0.2 0.2 0.2\n\nVelocities\n\n1 0 0 0 0 0 0\n3 0 0 0 0 0 0\n\n",
       "bad.data:16", "velocity for unknown atom 3");
  says(head2 + first + "2 1 0.1 2 0.2 0.2 0.2\n\nVelocities\n\n1 0 0 0 0 0 0 5\n", "bad.data:15",
       "expected: id vx vy vz wx wy wz");
  // one atom's velocity twice: the last had won in silence
  says(head2 + first + "2 1 0.1 2 0.2 0.2 0.2\n\nVelocities\n\n1 0 0 0 0 0 0\n1 1 0 0 0 0 0\n", "bad.data:16",
       "velocity for atom 1 given twice (also on line 15)");
  // atoms a little outside the box, as LAMMPS may leave them, are still read
  EXPECT_EQ(message(head2 + first + "2 1 0.1 2 -0.3 1.4 0.2 0 0 0\n"), "no error");
}

// A Velocities section cut short (a truncated copy of packed.data) or with no lines had been read as given,
// the atoms it left out at rest; an atom type the header does not declare, a section given twice and a
// stray word inside the Atoms section (which had ended the section there, refused only for its count, at the
// file's last line) are refused at their lines.
TEST(PackingReader, SectionsMustMatchTheHeaderAndComeOnce) {
  auto says = [&](const std::string& text, const std::string& what) {
    const std::string m = message(text);
    EXPECT_NE(m.find(what), std::string::npos) << m;
  };
  const std::string head =
      "t\n\n2 atoms\n2 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n";
  const std::string atoms = "1 1 0.1 2 0.5 0.5 0.5\n2 2 0.1 2 0.2 0.2 0.2\n";
  const std::string velocities = "\nVelocities\n\n";
  EXPECT_EQ(message(head + atoms + velocities + "1 0 0 0 0 0 0\n2 1 0 0 0 0 0\n"), "no error");
  says(head + atoms + velocities + "1 0 0 0 0 0 0\n",
       "bad.data:14: header declares 2 atoms (line 3), Velocities section has 1");
  says(head + atoms + velocities, "bad.data:14: header declares 2 atoms (line 3), Velocities section has 0");
  says(head + "1 1 0.1 2 0.5 0.5 0.5\n", "bad.data:9: header declares 2 atoms (line 3), Atoms section has 1");
  says(head + "1 1 0.1 2 0.5 0.5 0.5\n2 3 0.1 2 0.2 0.2 0.2\n",
       "bad.data:12: atom 2 has type 3, but the header (line 4) declares 2 atom types");
  says(head + "1 0 0.1 2 0.5 0.5 0.5\n", "bad.data:11: atom 1: atom types must be positive integers");
  says("t\n\n1 atoms\n0 atom types\n", "bad.data:4: bad atom type count");
  says(head + atoms + velocities + "1 0 0 0 0 0 0\n2 1 0 0 0 0 0\n" + velocities + "1 0 0 0 0 0 0\n",
       "bad.data:19: the Velocities section appears twice (also on line 14)");
  says(head + atoms + "\nAtoms # sphere\n\n3 1 0.1 2 0.5 0.5 0.5\n",
       "bad.data:14: the Atoms section appears twice (also on line 9)");
  says(head + "1 1 0.1 2 0.5 0.5 0.5\noops 2 1 0.1 2 0.2 0.2 0.2\n2 1 0.1 2 0.2 0.2 0.2\n",
       "bad.data:12: expected: id type diameter density x y z [ix iy iz] ('oops' starts no LAMMPS section)");
  // the other sections LAMMPS knows are still skipped, wherever they come: Masses, Coeffs, and the type
  // labels its write_data gives since 2022
  EXPECT_EQ(
      message(
          "t\n\n2 atoms\n2 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nMasses\n\n1 1\n2 1\n"
          "\nAtom Type Labels\n\n1 glass\n2 steel\n\nPair Coeffs # granular\n\n1 2\n\nAtoms # sphere\n\n" +
          atoms),
      "no error");
  // and a section LAMMPS knows not (a misspelt Velocities section had been skipped, the grains at rest), as
  // LAMMPS's read_data refuses one no fix named in its command defines
  says(head + atoms + "\nVelocity\n\n1 0.1 0 0 0 0 0\n2 0.1 0 0 0 0 0\n",
       "bad.data:14: expected: id type diameter density x y z [ix iy iz] ('Velocity' starts no LAMMPS "
       "section)");
  says(head + atoms + "\nMasses\n\n1 1\n2 1\n\nVelocity\n\n1 0.1 0 0 0 0 0\n",
       "bad.data:19: 'Velocity' is not a LAMMPS data file section (nor a header line)");
}

// The bench packing cut 100 lines into its Velocities section, as a probe's copy was.
TEST(PackingReader, ATruncatedVelocitiesSectionOfTheBenchPackingIsRefused) {
  std::ifstream in(std::string(PRESSRIG_LAMMPS_BENCH_DIR) + "/packed.data");
  std::string text, line;
  for (std::size_t n = 1; std::getline(in, line) && n <= 4013 + 1 + 100; ++n) text += line + "\n";
  const std::string m = message(text);
  EXPECT_NE(m.find("bad.data:4013: header declares 4000 atoms (line 3), Velocities section has 100"),
            std::string::npos)
      << m;
}

// LAMMPS reads a header keyword's words with any whitespace between them, and a box written with zero tilts
// is orthogonal: "0 1 xlo   xhi" had been refused as "missing xlo xhi line", named at the Atoms line.
TEST(PackingReader, HeaderKeywordsAreReadWordByWord) {
  const std::string atoms = "\nAtoms # sphere\n\n1 1 0.2 1000 0.5 0.5 0.5\n";
  std::istringstream spaced(
      "t\n\n1\tatoms\n0 1 xlo   xhi\n0 2 ylo\tyhi\n  0 3   zlo zhi  \n0.0 0.0 0.0 xy\txz  yz\n" + atoms);
  const Packing p = read_lammps_data(spaced, "spaced.data");
  ASSERT_EQ(p.particles.size(), 1u);
  EXPECT_EQ(p.box.lo, Vec3::Zero());
  EXPECT_EQ(p.box.hi, Vec3(1, 2, 3));
  auto says = [&](const std::string& text, const std::string& what) {
    const std::string m = message(text);
    EXPECT_NE(m.find(what), std::string::npos) << m;
  };
  const std::string head = "t\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n";
  says(head + "0.0 0.5 0 xy xz yz\n" + atoms,
       "bad.data:7: triclinic boxes are not supported (the tilts xy xz yz must be 0)");
  says(head + "0 0 xy xz yz\n" + atoms, "bad.data:7: bad xy xz yz line: expected `xy xz yz xy xz yz`");
  says("t\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi 2\n0 1 zlo zhi\n" + atoms,
       "bad.data:5: bad ylo yhi line: expected `lo hi ylo yhi`");
  says("t\n\n1 atoms\n0 1 xlo xhi\n0 1 zlo zhi\n" + atoms,
       "bad.data:6: missing ylo yhi line in the header (lines 1-6)");
  says("t\n\natoms 1\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n" + atoms,
       "bad.data:3: bad atom count: expected `N atoms`");
}

// The numbers are the doubles strtod gives for the file's text, to the bit: the LAMMPS comparison and any run
// from a file depend on it.
TEST(PackingReader, NumbersAreReadToTheBit) {
  const std::string path = std::string(PRESSRIG_LAMMPS_BENCH_DIR) + "/packed.data";
  const Packing p = read_lammps_data_file(path);
  std::ifstream in(path);
  std::string line;
  std::size_t atom = 0;
  bool in_atoms = false;
  while (std::getline(in, line) && atom < p.particles.size()) {
    if (line.rfind("Atoms", 0) == 0) in_atoms = true;
    if (!in_atoms || line.empty() || !std::isdigit(static_cast<unsigned char>(line[0]))) continue;
    std::istringstream fields(line);
    std::string id, type, diameter, density, x, y, z;
    fields >> id >> type >> diameter >> density >> x >> y >> z;
    ASSERT_EQ(p.particles.id[atom], std::stoll(id));
    EXPECT_EQ(p.particles.radius[atom], 0.5 * std::strtod(diameter.c_str(), nullptr)) << line;
    EXPECT_EQ(p.particles.position[atom],
              Vec3(std::strtod(x.c_str(), nullptr), std::strtod(y.c_str(), nullptr),
                   std::strtod(z.c_str(), nullptr)))
        << line;
    ++atom;
  }
  EXPECT_EQ(atom, 4000u);
}

TEST(PackingReader, AcceptsWhatStreamsAcceptedAndRefusesTheRestAtItsLine) {
  const std::string head =
      "t\r\n\r\n1 atoms\r\n0 1 xlo xhi\r\n0 1 ylo yhi\r\n0 1 zlo zhi\r\n\r\nAtoms # sphere\r\n\r\n";
  std::istringstream windows(head + "+3 1 +0.1 2e3 +.5 0.5 5e-1 0 +1 -1\r\n");  // CRLF and explicit signs
  const Packing p = read_lammps_data(windows, "windows.data");
  ASSERT_EQ(p.particles.size(), 1u);
  EXPECT_EQ(p.particles.id[0], 3);
  EXPECT_EQ(p.particles.radius[0], 0.05);
  EXPECT_EQ(p.particles.position[0], Vec3(0.5, 0.5, 0.5));
  EXPECT_EQ(p.particles.image[0][1], 1);
  // what from_chars reads but a packing must not hold
  EXPECT_NE(message(head + "1 1 inf 2 0.5 0.5 0.5\n")
                .find("bad.data:10: diameter and density must be > 0 and finite"),
            std::string::npos);
  EXPECT_NE(message(head + "1 1 0.1 2 nan 0.5 0.5\n")
                .find("bad.data:10: atom 1: its position is not a finite number"),
            std::string::npos);
  EXPECT_NE(message(head + "1 1 0.1 2 0.5 0.5 1e400\n").find("bad.data:10: expected: id type"),
            std::string::npos);
  EXPECT_NE(message(head + "1 1 0.1 2 0.5 0.5 ++0.5\n").find("bad.data:10: expected: id type"),
            std::string::npos);
  EXPECT_NE(message(head + "1.5 1 0.1 2 0.5 0.5 0.5\n").find("bad.data:10: expected: id type"),
            std::string::npos);
  // one damaged "line" of gigabytes is refused at its start, not read whole
  const std::string endless(max_line_length + 1, '7');
  EXPECT_NE(message(head + "1 1 0.1 2 0.5 0.5 " + endless + "\n").find("bad.data:10: line longer than 65536"),
            std::string::npos);
  EXPECT_EQ(message(head + "1 1 0.1 2 0.5 0.5 0.5 # " + std::string(max_line_length - 30, 'c') + "\n"),
            "no error");
  std::istringstream long_table("0 0 0 1e-4 #" + endless + "\n");
  try {
    read_xyzr(long_table, "t.xyzr", 2500.0);
    FAIL() << "read a line longer than the limit";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("t.xyzr:1: line longer than"), std::string::npos) << e.what();
  }
}

TEST(PackingReader, PlainXyzrTable) {
  std::istringstream in("# x y z r\n0 0 0 1e-4\n\n1e-3 0 0 2e-4  # big\n");
  const Packing p = read_xyzr(in, "t.xyzr", 2500.0);
  ASSERT_EQ(p.particles.size(), 2u);
  EXPECT_EQ(p.particles.radius[1], 2e-4);
  EXPECT_DOUBLE_EQ(p.box.lo.x(), -1e-4);
  EXPECT_DOUBLE_EQ(p.box.hi.x(), 1.2e-3);
  EXPECT_FALSE(p.box.periodic[0]);
  std::istringstream bad("0 0 0\n");
  EXPECT_THROW(read_xyzr(bad, "t.xyzr", 2500.0), std::runtime_error);
  std::istringstream extra("0 0 0 1 5\n");
  EXPECT_THROW(read_xyzr(extra, "t.xyzr", 2500.0), std::runtime_error);
  std::istringstream infinite("0 0 0 1e-4\n1e400 0 0 1e-4\n");
  EXPECT_THROW(read_xyzr(infinite, "t.xyzr", 2500.0), std::runtime_error);
  std::istringstream comments_only("# x y z r\n\n");
  try {
    read_xyzr(comments_only, "t.xyzr", 2500.0);
    ADD_FAILURE() << "a file of comments was read";
  } catch (const std::runtime_error& e) {  // the file, not a "line 0"
    EXPECT_NE(std::string(e.what()).find("t.xyzr: no grains (2 line(s) of comments or blanks)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace pressrig::dem
