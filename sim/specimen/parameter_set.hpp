// Named, documented model parameters with defaults and validation, resolved once at construction.
//
// Used by the specimen factory to turn the operator's override map into checked values, and by the run
// recorder's caller to write every value in effect into the run file. Configuration-time only: everything
// here may throw std::invalid_argument naming the model and the parameter. A built ParameterValues is a plain
// value, read-only: any thread may read it.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace pressrig::sim {

// `poisson` is a grain's Poisson ratio, (0, 0.5): k_n = 4 G / (1 - nu) has no meaning towards 1. `packing` is
// a solid volume fraction of spheres, (0, 0.74048]: none packs denser than fcc.
// `grain_modulus` is a grain material's shear modulus, (0, 1e12] Pa: diamond's is 4.8e11, and a skeleton much
// stiffer than the 1e8 N/m load train takes a whole servo tick's travel at first contact (32.5 kN in one tick
// at 1e15 Pa).
enum class ParameterConstraint {
  positive,
  non_negative,
  unit_interval,
  at_least_one,
  poisson,
  packing,
  grain_modulus
};

inline constexpr double densest_packing = 0.74048;  // pi / sqrt(18), fcc
inline constexpr double max_skeleton_modulus = 4e12;  // Pa: Y of diamond grains (1e12 Pa) densest, Z = 12

struct ParameterSpec {
  std::string name;
  double default_value = 0.0;
  std::string unit;  // "Pa", "s", "1", ...
  std::string description;
  ParameterConstraint constraint = ParameterConstraint::positive;
};

// A resolved parameter set: every spec'd name has a validated value.
class ParameterValues {
 public:
  // Throws std::invalid_argument "<model>: unknown parameter 'x' (known: ...)" or "<model>: parameter 'x' = v
  // must be ...".
  ParameterValues(const std::string& model, const std::vector<ParameterSpec>& specs,
                  const std::map<std::string, double>& overrides);

  double operator[](const std::string& name) const;
  const std::string& model() const { return model_; }

 private:
  std::string model_;
  std::map<std::string, double> values_;
};

}  // namespace pressrig::sim
