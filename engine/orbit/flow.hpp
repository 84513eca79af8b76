// The flow map of a model and its derivative, for shooting.
//
//     x(T) = phi_T(x0),   Phi(t) = d x(t) / d x0:   Phi' = J(t, x(t)) Phi,   Phi(0) = I,
//
// integrated by CVODES (BDF, Newton with the sweep integrator's linear solver: KLU for a sparse
// model from 16 unknowns on, sparse_newton.hpp, dense LU below) with forward sensitivities: the
// columns of Phi are the sensitivities of x with respect to the initial values, their right-hand
// sides J Phi formed from the model's own Jacobian (dense, or its sparse pattern scattered), and
// they take part in the error test, so Phi(T) is as accurate as x(T) (unless the settings leave
// them out of it: then only the state's error sets the steps, and Phi is a Newton matrix's
// accuracy). A model without a Jacobian gets forward difference quotients of its rhs (the same as
// CVODE's own, documented here because the sensitivities then inherit their error, ~sqrt(eps)).
// Phi(T) at the period of a cycle is its monodromy matrix (orbit.hpp).
//
// Every SUNDIALS handle has an owner; the memory is built once per Flow and reinitialised for
// each shot (CVodeReInit, CVodeSensReInit, the stop time set again after each, as CVODE 6.4.1
// keeps it across ReInit).
//
// A stop request whose grace is over (stop.hpp's abandon_due) ends every integration of a Flow
// at its next right-hand side evaluation with Interrupted: one shot of a slow model (the
// climbing wheel's, with its sensitivities) takes seconds to minutes.
#pragma once

#include "model.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <memory>
#include <span>

namespace oddsweep {

/// Tolerances of the shooting's integrations: tighter than a sweep's, as Newton on the
/// periodicity cannot converge below them.
struct FlowSettings {
  double rtol = 1e-10;
  double atol = 1e-12;
  long max_steps = 1000000;  ///< steps of one shot
  /// The sensitivities in the error test (Phi(T) as accurate as x(T): the multipliers'); false:
  /// they follow the state's steps, fewer and cheaper (a matrix that only steers Newton)
  bool sensitivities_in_error_test = true;
};

class Flow {
 public:
  /// The flow of `model` (which must outlive this), with sensitivities with respect to the
  /// first `columns` initial values (0: none).
  Flow(const Model& model, const FlowSettings& settings, std::size_t columns);
  ~Flow();
  Flow(const Flow&) = delete;
  Flow& operator=(const Flow&) = delete;

  /// x(T) from x0 over [0, T], T > 0; with `sensitivities` (n x columns) also d x(T) / d x0 of
  /// the first `columns` components. Throws IntegrationError with SUNDIALS' or the model's
  /// reason when the integration fails.
  void shoot(std::span<const double> x0, double period, Eigen::VectorXd& end,
             Eigen::MatrixXd* sensitivities);

  /// Integrates x0 over [0, T], handing the state at each of `times` (ascending, in [0, T]) to
  /// visit(k, t, y), and every event of the model's table (its directions `events`, +1 rising,
  /// -1 falling, 0 both) located on the way to on_event(which, t, y). Throws IntegrationError
  /// as shoot().
  void sample(std::span<const double> x0, double period, std::span<const double> times,
              std::span<const int> events,
              const std::function<void(std::size_t k, double t, std::span<const double>)>& visit,
              const std::function<void(std::size_t, double, std::span<const double>)>& on_event);

  /// Integrates x0 from t0 over [t0, t0 + T] with the sensitivities started from `start`
  /// (n x columns, at most the flow's columns): the tangent vectors Phi(t0 + T, t0) start,
  /// written to `tangents`, x(t0 + T) to `end`, and the state at each of `times` (ascending,
  /// in [t0, t0 + T]) handed to visit(k, t, y) on the way. Throws IntegrationError as shoot().
  void carry(std::span<const double> x0, double t0, double period, const Eigen::MatrixXd& start,
             std::span<const double> times,
             const std::function<void(std::size_t k, double t, std::span<const double>)>& visit,
             Eigen::VectorXd& end, Eigen::MatrixXd& tangents);

  /// d rhs / d x at (t, x): the model's Jacobian, or forward differences where it has none.
  void jacobian(double t, std::span<const double> x, Eigen::Ref<Eigen::MatrixXd> jac) const;

  /// Internal steps taken by every shot so far.
  long steps() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace oddsweep
