// The deepest overlap between the grains of a packing, found on a cell grid in O(N), so that a scene whose
// grains start overlapping beyond the stability limit can be refused before it runs (the monitor would call
// it a blow-up at step 0), also for a million grains. Pure function of its inputs; any thread.
#pragma once

#include <cstddef>

#include "sim/dem/domain.hpp"
#include "sim/dem/particles.hpp"

namespace pressrig::dem {

struct PairOverlap {
  std::size_t i = 0, j = 0;  // grain indices, i < j; meaningful when fraction > 0
  double fraction = 0.0;     // overlap / the smaller radius, as the stability monitor measures it; 0: none
  bool same_centre = false;  // the two centres coincide (no contact normal exists): reported before any other
};

// Distances are minimum-image on the periodic axes of `box`, which must hold more than two contacts on each
// (Box::check_periodic_room), so that no pair touches through two images.
PairOverlap deepest_overlap(const ParticleSystem& grains, const Box& box);

}  // namespace pressrig::dem
