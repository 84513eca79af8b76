// What the shooting tests (test_orbit.cpp, test_multiple_shooting.cpp) share about the orbits
// of the normal forms of orbit_test_models.hpp: a seed on a circle the cycle is near, a model's
// symmetries as the shooting takes them, and the multiplier the closed forms give.
#pragma once

#include "model.hpp"
#include "orbit.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <complex>
#include <cstddef>
#include <numbers>
#include <span>
#include <string>
#include <utility>

namespace oddsweep::test_models {

/// The circle of radius `radius` turning at 2 pi / period in the first two of `n` components
/// (the others 0), started at angle 0.05, off the phase the orbit converges to: the state at
/// t = 0 and the whole curve (where multiple shooting starts its segments; one shot reads only
/// the state). A seed off the cycle by the factors of radius and period the callers give.
inline OrbitSeed circle_seed(double radius, double period, std::size_t n = 2) {
  const auto at = [radius, period, n](double t) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    x(0) = radius * std::cos(0.05 + 2 * std::numbers::pi * t / period);
    x(1) = radius * std::sin(0.05 + 2 * std::numbers::pi * t / period);
    return x;
  };
  OrbitSeed seed;
  seed.state = at(0);
  seed.period = period;
  seed.curve = at;
  seed.source = "test";
  return seed;
}

/// The model's continuous symmetry `which` (Model::apply_symmetry), named `name`.
inline OrbitSymmetry model_symmetry(const Model& model, std::size_t which, std::string name) {
  return {std::move(name),
          [&model, which](double s, std::span<const double> x, std::span<double> out) {
            model.apply_symmetry(which, s, x, out);
          }};
}

/// G^power of the model's discrete symmetry (Model::apply_discrete_symmetry).
inline DiscreteSymmetry model_discrete_symmetry(const Model& model, int power) {
  return {[&model](int k, std::span<const double> x, std::span<double> out) {
            model.apply_discrete_symmetry(k, x, out);
          },
          power};
}

/// The nontrivial multiplier: the one not flagged trivial (a planar cycle has two).
inline std::complex<double> nontrivial(const Orbit& orbit) {
  for (Eigen::Index i = 0; i < orbit.multipliers.size(); ++i) {
    if (!orbit.trivial[static_cast<std::size_t>(i)]) return orbit.multipliers(i);
  }
  return {kNaN, kNaN};
}

}  // namespace oddsweep::test_models
