#include "sim/dem/contact_batch.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pressrig::dem {

namespace {

// One loop over the lanes, written in components: the compiler vectorizes it (`omp simd`), with selects for
// the branches. The parts' scalar steps are the ones ContactLaw::evaluate uses, so a contact gets the same
// bits in a batch as alone. The paper's damping needs sqrt(d), a square root the LAMMPS form does not: the
// loop is instantiated with and without it.
template <bool with_paper_damping>
[[gnu::always_inline]] inline void evaluate_lanes(const ContactLaw& law, double dt, ContactBatch& b) {
  const HertzNormal normal = law.normal;
  const MassScaledDamping mass_scaled = law.mass_scaled_damping;
  const BrilliantovDamping paper = law.contact_damping;
  const double stiffness_factor = law.tangential.stiffness_factor;
  const double friction = law.tangential.friction;
  // limit_damping as a floor, so the loop has no branch on it
  const double least_normal_force = law.forbid_attraction ? 0.0 : -std::numeric_limits<double>::infinity();
  const auto n_contacts = static_cast<int>(b.size);
#pragma omp simd
  for (int c = 0; c < n_contacts; ++c) {
    const double distance = std::sqrt(b.distance_sq[c]);
    const double inverse = 1.0 / distance;
    const double nx = b.branch_x[c] * inverse, ny = b.branch_y[c] * inverse, nz = b.branch_z[c] * inverse;
    const double ri = b.radius_i[c], rj = b.radius_j[c], mi = b.mass_i[c], mj = b.mass_j[c];
    const double overlap = (ri + rj) - distance;
    const double effective_radius = ri * rj / (ri + rj);
    const double effective_mass = mi * mj / (mi + mj);
    const double contact_radius = std::sqrt(effective_radius * overlap);
    const double vx = b.velocity_x[c], vy = b.velocity_y[c], vz = b.velocity_z[c];
    const double normal_velocity = vx * nx + vy * ny + vz * nz;
    const double wx = b.spin_x[c], wy = b.spin_y[c], wz = b.spin_z[c];
    const double tx = (vx - normal_velocity * nx) + (ny * wz - nz * wy);
    const double ty = (vy - normal_velocity * ny) + (nz * wx - nx * wz);
    const double tz = (vz - normal_velocity * nz) + (nx * wy - ny * wx);

    DampingCoefficients damping = mass_scaled.coefficients(effective_mass, contact_radius);
    if constexpr (with_paper_damping) {
      const DampingCoefficients p = paper.coefficients(overlap);
      damping.normal += p.normal;
      damping.tangential += p.tangential;
    }
    double fn = normal.force(contact_radius, overlap) - damping.normal * normal_velocity;
    fn = std::max(fn, least_normal_force);

    double sx = b.spring_x[c], sy = b.spring_y[c], sz = b.spring_z[c];
    const double off_plane = sx * nx + sy * ny + sz * nz;
    const double before = sx * sx + sy * sy + sz * sz;
    sx -= off_plane * nx;
    sy -= off_plane * ny;
    sz -= off_plane * nz;
    const double restore = MindlinTangential::rotation_factor(before, sx * sx + sy * sy + sz * sz, off_plane);
    const double increment = stiffness_factor * contact_radius * dt;
    sx = sx * restore - increment * tx;
    sy = sy * restore - increment * ty;
    sz = sz * restore - increment * tz;
    double fx = sx - damping.tangential * tx, fy = sy - damping.tangential * ty,
           fz = sz - damping.tangential * tz;
    const double cap = MindlinTangential::coulomb_cap(friction, fn);
    const double total_sq = fx * fx + fy * fy + fz * fz;
    const bool slipping = MindlinTangential::slips(total_sq, cap);
    const double scale = MindlinTangential::slip_scale(total_sq, cap);
    fx *= scale;
    fy *= scale;
    fz *= scale;
    // a slipping contact's spring is reset so that spring + damping is the capped force
    const double reset_x = fx + damping.tangential * tx;
    const double reset_y = fy + damping.tangential * ty;
    const double reset_z = fz + damping.tangential * tz;
    b.spring_x[c] = slipping ? reset_x : sx;
    b.spring_y[c] = slipping ? reset_y : sy;
    b.spring_z[c] = slipping ? reset_z : sz;
    b.sliding[c] = slipping ? 1 : 0;

    b.force_x[c] = fn * nx + fx;
    b.force_y[c] = fn * ny + fy;
    b.force_z[c] = fn * nz + fz;
    // moment = n x F_t; the torques act at the contact point, r - d/2 from each centre
    const double mx = ny * fz - nz * fy, my = nz * fx - nx * fz, mz = nx * fy - ny * fx;
    const double arm_i = -(ri - 0.5 * overlap), arm_j = -(rj - 0.5 * overlap);
    b.torque_i_x[c] = arm_i * mx;
    b.torque_i_y[c] = arm_i * my;
    b.torque_i_z[c] = arm_i * mz;
    b.torque_j_x[c] = arm_j * mx;
    b.torque_j_y[c] = arm_j * my;
    b.torque_j_z[c] = arm_j * mz;
  }
}

}  // namespace

// One clone per instruction set, picked when the program loads: baseline x86-64 (not vectorized), AVX2,
// AVX-512. The DEM
// library is built without floating-point contraction, so every clone gives the same bits.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4")))
#endif
void evaluate_batch(const ContactLaw& law, double dt, ContactBatch& batch) {
  if (law.contact_damping.active())
    evaluate_lanes<true>(law, dt, batch);
  else
    evaluate_lanes<false>(law, dt, batch);
}

}  // namespace pressrig::dem
