// SpecimenModel: what the simulated frame presses on.
//
// Lifecycle: built once by make_specimen() (specimen_factory.hpp) from a SpecimenGeometry and named
// parameters, then owned by one SimulatedFrame, which calls step() once per servo tick with a fixed dt.
// Threading: single-threaded; the frame's thread is the only caller. step() never throws and never
// allocates: it is on the servo hot path.
//
// Units: SI. `compression` is the specimen's shortening from its fill height (m, positive in compression);
// the returned force is compressive (N), 0 when the platen is not in contact.
#pragma once

#include <string>

#include "drivers/frame_types.hpp"

namespace pressrig::sim {

class SpecimenModel {
 public:
  virtual ~SpecimenModel() = default;

  // Advances the specimen's internal state by dt at the given compression; returns the force it exerts.
  virtual double step(double compression, double dt) = 0;
  // dForce/dCompression for an instantaneous increment at the last step (N/m); the frame uses it to solve
  // the frame compliance implicitly and to schedule its control gains.
  virtual double tangent_stiffness() const = 0;

  virtual const frame::SpecimenGeometry& geometry() const = 0;
  // Current height (fill height minus the last compression while the platen presses on it; its rest height
  // when the platen has left it, which cannot stretch it), m.
  virtual double height() const = 0;
  // Height the specimen would have if unloaded now (fill height minus its permanent compaction), m.
  virtual double rest_height() const = 0;
  double volume() const { return height() * geometry().area; }
  // Solid volume fraction at the current height (grain volume is conserved); NaN for a non-granular model.
  virtual double volume_fraction() const = 0;

  virtual std::string name() const = 0;
  virtual bool broken() const = 0;
};

}  // namespace pressrig::sim
