#include "sim/specimen/relaxation_spectrum.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace pressrig::sim {
namespace {
constexpr std::size_t max_modes = 256;
}

double RelaxationLaw::tau_min() const { return std::exp(-(1.0 - A - B) / C); }

double RelaxationLaw::paper_form(double t) const { return A + B * std::exp(-t / tau1) - C * std::log(t); }

RelaxationSpectrum::RelaxationSpectrum(const RelaxationLaw& law, const char* model) {
  const auto fail = [&](const std::string& what) {
    throw std::invalid_argument(std::string(model) + ": relaxation spectrum: " + what);
  };
  if (!(law.B >= 0.0 && law.C >= 0.0 && law.A > 0.0)) fail("A must be > 0, B and C >= 0");
  if (!(law.A + law.B < 1.0)) fail("A + B must be < 1 (the logarithmic part 1 - A - B sets tau_min)");
  if (!(law.tau1 > 0.0 && law.tau_max > 0.0)) fail("tau1 and tau_max must be > 0");

  taus_.push_back(law.tau1);
  weights_.push_back(law.B);
  if (law.C > 0.0) {
    const double spacing = std::numbers::ln10 / law.modes_per_decade;
    const double log_tau_min = -(1.0 - law.A - law.B) / law.C;
    const double log_tau_max = std::log(law.tau_max);
    if (!(log_tau_max > log_tau_min)) fail("tau_max must exceed tau_min = exp(-(1 - A - B)/C)");
    const double count = (log_tau_max - log_tau_min) / spacing;
    if (count > static_cast<double>(max_modes)) {
      std::ostringstream message;
      message << "C = " << law.C << " needs " << count << " modes (tau_min = " << std::exp(log_tau_min)
              << " s); raise C or lower 1 - A - B";
      fail(message.str());
    }
    const double edge = log_tau_min + std::numbers::egamma;
    for (double log_tau = edge + 0.5 * spacing; log_tau <= log_tau_max; log_tau += spacing) {
      taus_.push_back(std::exp(log_tau));
      weights_.push_back(law.C * spacing);
    }
  }
  double total = 0.0;
  for (double weight : weights_) total += weight;
  equilibrium_fraction_ = 1.0 - total;
  if (equilibrium_fraction_ <= 0.0) fail("the spectrum relaxes the stress below zero (C too large)");
  history_.assign(taus_.size(), 0.0);
  decay_.assign(taus_.size(), 0.0);
}

double RelaxationSpectrum::relaxation(double t) const {
  double value = equilibrium_fraction_;
  for (std::size_t m = 0; m < taus_.size(); ++m) value += weights_[m] * std::exp(-t / taus_[m]);
  return value;
}

void RelaxationSpectrum::set_time_step(double dt) {
  dt_ = dt;
  for (std::size_t m = 0; m < taus_.size(); ++m) decay_[m] = std::exp(-dt / taus_[m]);
}

}  // namespace pressrig::sim
