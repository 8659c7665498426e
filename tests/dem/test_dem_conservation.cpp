// Conservation laws on dense random periodic packings: energy without damping or friction, linear momentum
// with everything on, and forces independent of the OpenMP thread count.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "sim/dem/measurements.hpp"
#include "tests/dem/dem_test_scenes.hpp"
#include "tests/dem/expect_identical_grains.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

DemSystem packing_system(const RandomPackingSpec& spec, const ContactParameters& p, double dt, int threads,
                         GlobalDrag drag = {}, bool sort = false) {
  const Material glass;
  auto [grains, box] = random_packing(spec, glass);
  DemSettings s;
  s.time_step = dt;
  s.skin = 0.2 * spec.radius;
  s.threads = threads;
  s.sort_grains = sort;
  const ContactLaw law = make_contact_law(glass, glass, p, "test packing");
  return DemSystem(std::move(grains), box, {}, law, law, drag, s);
}

double total_energy(const DemSystem& s) {
  return kinetic_energy(s.particles()).total() + contact_elastic_energy(s);
}

TEST(Conservation, EnergyWithoutDampingOrFriction) {
  ContactParameters p;
  p.friction = 0.0;
  RandomPackingSpec spec;
  DemSystem system = packing_system(spec, p, 5e-9, 1);
  const double e0 = total_energy(system);
  double worst = 0.0;
  std::size_t contacts_seen = 0;
  for (int block = 0; block < 40; ++block) {
    system.run(100);
    worst = std::max(worst, std::abs(total_energy(system) / e0 - 1.0));
    contacts_seen += contact_statistics(system).grain_contacts;
  }
  EXPECT_GT(contacts_seen, 100u) << "the gas must actually collide";
  EXPECT_LT(worst, 2e-4);
  // the same gas with dt four times larger drifts more: the error is the integrator's, not a bookkeeping slip
  DemSystem coarse = packing_system(spec, p, 2e-8, 1);
  double worst_coarse = 0.0;
  for (int block = 0; block < 10; ++block) {
    coarse.run(100);
    worst_coarse = std::max(worst_coarse, std::abs(total_energy(coarse) / e0 - 1.0));
  }
  EXPECT_GT(worst_coarse, worst);
}

TEST(Conservation, FrictionAndDampingDissipateButConserveMomentum) {
  ContactParameters p;
  p.friction = 0.3;
  p.gamma_n = 2e-2;
  p.gamma_t = 2e-3;
  p.eta_n0 = 1e10;
  RandomPackingSpec spec;
  DemSystem system = packing_system(spec, p, 5e-9, 1);
  auto momentum = [](const ParticleSystem& g) {
    Vec3 total = Vec3::Zero();
    double scale = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      total += g.mass[i] * g.velocity[i];
      scale += g.mass[i] * g.velocity[i].norm();
    }
    return std::make_pair(total, scale);
  };
  const auto [p0, scale] = momentum(system.particles());
  const double e0 = total_energy(system);
  std::size_t sliding_seen = 0;
  for (int block = 0; block < 30; ++block) {
    system.run(100);
    sliding_seen += contact_statistics(system).sliding_contacts;
  }
  const auto [p1, unused] = momentum(system.particles());
  EXPECT_LT((p1 - p0).norm(), 1e-12 * scale);
  EXPECT_LT(total_energy(system), 0.97 * e0);
  EXPECT_GT(sliding_seen, 0u);
}

TEST(Conservation, DragTakesMomentumOutAtTheStokesRate) {
  // The contacts conserve momentum (above), so only the drag changes it. Each grain's momentum decays at
  // 6 pi eta r / m = 9 eta / (2 rho r^2), 1.8e5 1/s here: the gas given a common drift U keeps
  // exp(-k t) of it, k averaged over the grains by mass (their radii differ by up to 5 %). Until 2026-12-24
  // this test asked only that the kinetic energy fall, which friction alone does.
  ContactParameters p;
  RandomPackingSpec spec;
  GlobalDrag drag;
  drag.viscosity = 1.0;
  const Vec3 drift(3.0, -1.0, 0.5);  // m/s, as large as the gas's own speeds
  auto drifting = [&](GlobalDrag with) {
    DemSystem system = packing_system(spec, p, 5e-9, 1, with);
    for (auto& v : system.mutable_particles().velocity) v += drift;
    system.refresh();
    return system;
  };
  auto momentum = [](const ParticleSystem& g) {
    Vec3 total = Vec3::Zero();
    for (std::size_t i = 0; i < g.size(); ++i) total += g.mass[i] * g.velocity[i];
    return total;
  };
  DemSystem dragged = drifting(drag);
  DemSystem free = drifting(GlobalDrag{});
  const ParticleSystem& g = dragged.particles();
  const Vec3 p0 = momentum(g);
  double mass = 0.0, rate = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    mass += g.mass[i];
    rate += g.mass[i] * 9.0 * drag.viscosity / (2.0 * Material{}.density * g.radius[i] * g.radius[i]);
  }
  rate /= mass;
  dragged.run(1000);
  free.run(1000);
  const double t = 1000 * 5e-9;
  ASSERT_GT(rate * t, 0.5) << "the drag must have time to act";
  const Vec3 expected = std::exp(-rate * t) * p0;
  EXPECT_LT((momentum(dragged.particles()) - expected).norm(), 0.01 * p0.norm())  // measured 0.2 %
      << momentum(dragged.particles()).transpose() << " against " << expected.transpose();
  EXPECT_LT((momentum(free.particles()) - p0).norm(), 1e-12 * p0.norm()) << "without drag it is conserved";
}

// A 300-grain random packing with friction and contact damping, run on `threads` threads.
DemSystem threads_test_packing(int threads) {
  ContactParameters p;
  p.friction = 0.3;
  p.gamma_n = 2e-3;
  p.gamma_t = 2e-4;
  RandomPackingSpec spec;
  spec.n = 300;
  return packing_system(spec, p, 5e-9, threads);
}

void expect_identical_trajectories(const DemSystem& one, const DemSystem& other) {
  expect_identical_grains(one, other);
  if (::testing::Test::HasFatalFailure()) return;
  EXPECT_EQ(stress(one).contact, stress(other).contact);
  // Every pair's state as the measurements and the next rebuild see it. On several threads a crossing
  // contact's state lives in its mirror during a run and goes back to the entry at the end (forces.cpp).
  expect_identical_contacts(one, other);
}

TEST(Threads, OneAndTwoThreadsGiveIdenticalTrajectories) {
  DemSystem one = threads_test_packing(1);
  DemSystem two = threads_test_packing(2);
  expect_identical_trajectories(one, two);  // the forces evaluated at construction, before any step
  one.run(1000);
  two.run(1000);
  ASSERT_GT(one.neighbours().rebuild_count(), 1u) << "the run should cross neighbour-list rebuilds";
  expect_identical_trajectories(one, two);
}

// Between runs the caller may change any grain's velocity and spin, or the box with the grains in it. On two
// threads a chunk reads the other chunk's border grains from its own copies of them (forces.cpp): the next
// run must see the edits there too.
TEST(Threads, EditsBetweenRunsReachTheOtherChunksCopiesOfItsGrains) {
  DemSystem one = threads_test_packing(1);
  DemSystem two = threads_test_packing(2);
  auto edit = [](DemSystem& system, int round) {
    auto& grains = system.mutable_particles();
    for (std::size_t i = 0; i < grains.size(); ++i) {
      grains.velocity[i] = -0.5 * grains.velocity[i] + Vec3(0.01 * round, 0.0, -0.02);
      grains.angular_velocity[i] += Vec3(0.0, 50.0 * round, 0.0);
    }
    Box squeezed = system.box();
    squeezed.hi.x() -= 1e-3 * squeezed.length().x();
    system.set_box(squeezed, true);
  };
  for (int round = 1; round <= 3; ++round) {
    one.run(150);
    two.run(150);
    edit(one, round);
    edit(two, round);
  }
  one.run(150);
  two.run(150);
  expect_identical_trajectories(one, two);
}

// The random packing's grains are in random order, so every chunk's rows name grains of most other chunks:
// each chunk then keeps ghosts of several others and writes its own grains' ghosts into several chunks'
// parts of the buffers (forces.cpp), and with four threads on this project's two cores the threads also
// lose their cores mid-step.
TEST(Threads, FourThreadsOnGrainsInRandomOrderMatchOneThread) {
  DemSystem one = threads_test_packing(1);
  DemSystem four = threads_test_packing(4);
  for (int segment = 0; segment < 3; ++segment) {  // several runs: each starts by refilling the ghosts
    one.run(200);
    four.run(200);
  }
  expect_identical_trajectories(one, four);
}

// A cup-like scene: periodic in x and y, a floor and a plate moving down in z. Three threads split 300 grains
// into chunks whose borders fall inside the packing, so border grains (read, through their ghosts, by
// another chunk's rows or mirrors) and wall contacts are both in play.
TEST(Threads, OneAndThreeThreadsAgreeWithAMovingPlate) {
  ContactParameters p;
  p.friction = 0.5;
  p.gamma_n = 2e-3;
  p.gamma_t = 2e-4;
  RandomPackingSpec spec;
  spec.n = 300;
  auto run = [&](int threads) {
    const Material glass;
    auto [grains, box] = random_packing(spec, glass);
    box.periodic[2] = false;
    Wall floor;
    floor.point = box.lo;
    floor.normal = Vec3::UnitZ();
    Wall plate;
    plate.point = box.hi;
    plate.normal = -Vec3::UnitZ();
    plate.velocity = Vec3(0.0, 0.0, -0.05);
    DemSettings s;
    s.time_step = 5e-9;
    s.skin = 0.2 * spec.radius;
    s.threads = threads;
    const ContactLaw law = make_contact_law(glass, glass, p, "threads test");
    DemSystem system(std::move(grains), box, {floor, plate}, law, law, GlobalDrag{}, s);
    system.run(400);
    system.run(400);
    return system;
  };
  const DemSystem one = run(1);
  const DemSystem three = run(3);
  expect_identical_trajectories(one, three);
  std::size_t wall_contacts = 0;
  for (std::size_t i = 0; i < one.particles().size(); ++i) {
    for (std::size_t w = 0; w < 2; ++w) {
      ASSERT_EQ(one.wall_contacts()[w].force[i], three.wall_contacts()[w].force[i]) << "grain " << i;
      ASSERT_EQ(one.wall_contacts()[w].work[i], three.wall_contacts()[w].work[i]) << "grain " << i;
      wall_contacts += one.wall_contacts()[w].touching[i];
    }
  }
  EXPECT_GT(wall_contacts, 10u) << "the grains should press on the walls";
  EXPECT_GT(wall_work(one), 0.0) << "the plate pushes the grains";
  EXPECT_EQ(wall_work(one), wall_work(three));
  EXPECT_EQ(one.walls()[1].point, three.walls()[1].point);
  EXPECT_NEAR(one.walls()[1].point.z(), one.box().hi.z() - 800 * 5e-9 * 0.05, 1e-15);
}

// Above 64k grains the sweep takes its prefetching variant (forces.cpp). A slightly compressed fcc crystal of
// 70 304 grains, every nearest-neighbour pair in contact, run on 1 and 2 threads: identical bits, and the
// crystal pushes outwards.
TEST(Threads, ALargeCrystalTakesThePrefetchingSweepWithIdenticalResults) {
  const Material glass;
  const double radius = 1e-4;
  const int cells = 26;  // 4 * 26^3 = 70 304 grains
  const double lattice = std::sqrt(2.0) * 2.0 * radius * (1.0 - 1e-3);
  auto run = [&](int threads) {
    ParticleSystem grains;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    for (int x = 0; x < cells; ++x)
      for (int y = 0; y < cells; ++y)
        for (int z = 0; z < cells; ++z)
          for (const Vec3& b : basis)
            grains.add(lattice * (Vec3(x + 0.25, y + 0.25, z + 0.25) + b), radius, glass.density,
                       1e-3 * Vec3(u(rng), u(rng), u(rng)));
    Box box;
    box.hi = Vec3::Constant(cells * lattice);
    ContactParameters p;
    p.friction = 0.3;
    p.gamma_n = 2e-3;
    DemSettings s;
    s.time_step = 5e-9;
    s.skin = 0.2 * radius;
    s.threads = threads;
    const ContactLaw law = make_contact_law(glass, glass, p, "crystal");
    DemSystem system(std::move(grains), box, {}, law, law, GlobalDrag{}, s);
    system.run(10);
    return system;
  };
  const DemSystem one = run(1);
  const DemSystem two = run(2);
  ASSERT_GT(one.particles().size(), 65536u);
  expect_identical_trajectories(one, two);
  EXPECT_GT(stress(one).contact_pressure(), 0.0);
  EXPECT_EQ(contact_statistics(one).grain_contacts, 6 * one.particles().size());
}

TEST(Sorting, ReorderingGrainsByCellKeepsThePhysics) {
  ContactParameters p;
  p.friction = 0.3;
  p.gamma_n = 2e-3;
  RandomPackingSpec spec;
  DemSystem plain = packing_system(spec, p, 5e-9, 1);
  DemSystem sorted = packing_system(spec, p, 5e-9, 2, {}, true);
  plain.run(600);
  sorted.run(600);
  ASSERT_GT(sorted.neighbours().rebuild_count(), 1u);
  std::vector<std::size_t> index_of(spec.n + 1);
  bool reordered = false;
  for (std::size_t i = 0; i < spec.n; ++i) {
    index_of[static_cast<std::size_t>(sorted.particles().id[i])] = i;
    reordered = reordered || sorted.particles().id[i] != static_cast<std::int64_t>(i + 1);
  }
  EXPECT_TRUE(reordered);
  const double length = plain.box().length().x();
  for (std::size_t i = 0; i < spec.n; ++i) {
    const std::size_t k = index_of[static_cast<std::size_t>(plain.particles().id[i])];
    // same physics, different summation order: round-off only
    EXPECT_LT((plain.particles().unwrapped(i, plain.box().length()) -
               sorted.particles().unwrapped(k, sorted.box().length()))
                  .norm(),
              1e-12 * length);
    EXPECT_LT((plain.particles().velocity[i] - sorted.particles().velocity[k]).norm(), 1e-9 * spec.speed);
  }
  EXPECT_NEAR(stress(plain).contact_pressure(), stress(sorted).contact_pressure(),
              1e-8 * std::abs(stress(plain).contact_pressure()));
}

}  // namespace
}  // namespace pressrig::dem
