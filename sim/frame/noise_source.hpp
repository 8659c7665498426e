// NoiseSource: the deterministic random numbers of a simulated frame (measurement noise).
//
// xoshiro256** seeded through splitmix64, so one 64-bit seed fixes the whole stream; Gaussian deviates by
// Marsaglia's polar method (no trigonometry), the spare deviate kept for the next call. Same seed and same
// call sequence => bit-identical numbers on every platform with IEEE doubles. Owned by one frame;
// single-threaded; header-only because it runs several times per servo tick.
#pragma once

#include <cmath>
#include <cstdint>

namespace pressrig::sim {

class NoiseSource {
 public:
  explicit NoiseSource(std::uint64_t seed) {
    for (auto& word : state_) word = splitmix64(seed);
  }

  std::uint64_t next_bits() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t shifted = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= shifted;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  // Uniform in [-1, 1).
  double next_symmetric() { return static_cast<double>(next_bits() >> 11) * 0x1.0p-52 - 1.0; }

  double next_gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0;
    double v = 0.0;
    double s = 0.0;
    do {
      u = next_symmetric();
      v = next_symmetric();
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double scale = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * scale;
    has_spare_ = true;
    return u * scale;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  std::uint64_t state_[4] = {};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace pressrig::sim
