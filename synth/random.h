// A seeded random source whose numbers depend only on the seed (not on the C++ library's
// distribution implementations), so the same spec and seed give the same bytes everywhere.
#pragma once

#include <cstdint>
#include <string>

namespace glamr::synth {

class Rng {
 public:
  explicit Rng(uint64_t seed);
  uint64_t NextU64();                      // splitmix64
  double Uniform();                        // [0, 1)
  double Uniform(double lo, double hi);    // [lo, hi)
  int UniformInt(int lo, int hi);          // [lo, hi] inclusive
  double Normal();                         // standard normal (Box-Muller)
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }
  bool Bernoulli(double p) { return Uniform() < p; }

 private:
  uint64_t state_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

// A child seed for stream `name` of seed `seed` (sequence i, person k, ...).
uint64_t DeriveSeed(uint64_t seed, const std::string& name, uint64_t index = 0);

}  // namespace glamr::synth
