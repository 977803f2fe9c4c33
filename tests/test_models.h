#pragma once
// Models and random states shared by the library tests.

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"

namespace brachio::testing {

/// Every preset, named here so that a preset the library loses is a failure, not a skipped case.
inline const std::vector<std::string>& Presets() {
  static const std::vector<std::string> names = {"table1", "ladder-tuned", "swingup-tuned", "point-mass", "acromonk"};
  return names;
}

/// The paper's robot in its four models (l1 = l2 = 0.5 m), for the tests about its geometry and
/// its ladders (0.3 to 0.95 m apart); AcroMonk (reach 0.63 m) has its own in interop_test.
inline const std::vector<std::string>& PaperPresets() {
  static const std::vector<std::string> names = {"table1", "ladder-tuned", "swingup-tuned", "point-mass"};
  return names;
}

inline model::Parameters Load(const std::string& name) { return model::LoadModel(name).parameters; }

/// Random states: angles over two full turns (the dynamics are 2π-periodic, and θ2 beyond ±π is
/// still a valid configuration), rates up to 10 rad/s (the elbow drive reaches about 12.6 rad/s).
struct StateSampler {
  std::mt19937 rng;
  explicit StateSampler(unsigned seed) : rng(seed) {}
  double Uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  model::State Next() {
    model::State x;
    x << Uniform(-2.0 * M_PI, 2.0 * M_PI), Uniform(-2.0 * M_PI, 2.0 * M_PI), Uniform(-10.0, 10.0),
        Uniform(-10.0, 10.0);
    return x;
  }
  /// A friction sign: −1, 0 or +1.
  double Sign() { return static_cast<double>(std::uniform_int_distribution<int>(-1, 1)(rng)); }
};

}  // namespace brachio::testing
