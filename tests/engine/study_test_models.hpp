// Two small models for the study and plan tests, registered in a local registry, so that
// these tests depend on no model of studies/.
//
//   toy:  a damped rotor, I theta'' = -kappa theta - Gamma theta' (+ kappa_a, N unused by the
//         equations), with bounded, unbounded and integer parameters, two observables and
//         one two-column series: every kind of name a study can refer to;
//   bare: one parameter, one observable, no series.
#pragma once

#include "model.hpp"
#include "registry.hpp"

#include <cmath>
#include <memory>
#include <span>

namespace oddsweep::test_models {

/// theta, omega = theta' of a damped rotor; the observer keeps the last |theta|.
class DampedRotor final : public Model {
 public:
  DampedRotor(double kappa, double gamma, double inertia)
      : kappa_(kappa), gamma_(gamma), inertia_(inertia) {}

  std::size_t state_size() const override { return 2; }
  void initial_state(std::span<double> y) const override {
    y[0] = 1.0;
    y[1] = 0.0;
  }
  void rhs(double, std::span<const double> y, std::span<double> dydt) const override {
    dydt[0] = y[1];
    dydt[1] = (-kappa_ * y[0] - gamma_ * y[1]) / inertia_;
  }
  void series(double, std::span<const double> y, std::span<double> values) const override {
    values[0] = y[0];
    values[1] = y[1];
  }
  std::unique_ptr<Observer> observer() const override { return std::make_unique<Last>(); }

 private:
  struct Last final : Observer {
    double amplitude = 0;
    bool sample(double, std::span<const double> y) override {
      amplitude = std::abs(y[0]);
      return true;
    }
    void finish(std::span<double> values) override {
      for (double& value : values) value = std::nan("");  // not measured by this observer
      values[0] = amplitude;
    }
  };
  double kappa_, gamma_, inertia_;
};

inline ModelInfo toy_info() {
  ModelInfo info;
  info.name = "toy";
  info.summary = "damped rotor for the study tests";
  info.parameters = {
      {"kappa", 1.0, "N m/rad", 0.0, kInfinity, "hinge stiffness", false},
      {"Gamma", 0.5, "N m s/rad", 0.0, kInfinity, "hinge damping", false},
      {"I", 2.0, "kg m^2", 1e-9, kInfinity, "moment of inertia", false},
      {"kappa_a", 0.0, "N m/rad", -1.0, 1.0, "odd stiffness", false},
      {"N", 4.0, "1", 1.0, 64.0, "number of hinges", true},
  };
  info.observables = {{"amplitude", "rad", "last |theta|", 1},
                      {"frequency", "rad/s", "not measured", 1}};
  info.series = {{"angles", "rad", "theta and theta'", 2}};
  info.integrator.method = Method::cvode_bdf;
  info.integrator.rtol = 1e-7;
  info.integrator.atol = 1e-9;
  info.integrator.t_end = 20.0;
  info.integrator.max_steps = 5000;
  info.integrator.sample_dt = 0.05;
  info.integrator.record_dt = 0.1;
  info.create = [](const ParameterValues& p) {
    return std::make_unique<DampedRotor>(p("kappa"), p("Gamma"), p("I"));
  };
  return info;
}

inline ModelInfo bare_info() {
  ModelInfo info;
  info.name = "bare";
  info.summary = "one parameter, no series";
  info.parameters = {{"kappa", 1.0, "N m/rad", 0.0, kInfinity, "hinge stiffness", false}};
  info.observables = {{"energy", "J", "unused", 1}};
  info.create = [](const ParameterValues& p) {
    return std::make_unique<DampedRotor>(p("kappa"), 0.5, 2.0);
  };
  return info;
}

inline ModelRegistry registry() {
  ModelRegistry models;
  models.add(toy_info());
  models.add(bare_info());
  return models;
}

}  // namespace oddsweep::test_models
