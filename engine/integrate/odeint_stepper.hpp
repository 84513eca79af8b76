// The engine's explicit integrator for small non-stiff models: Boost.Odeint's Dormand-Prince
// 5(4) (runge_kutta_dopri5 in a controlled stepper with dense output), on a fixed-size state
// (std::array) up to kOdeintFixedSizeMax unknowns and a std::vector beyond.
//
// Why it exists next to ARKODE's ERKStep with the same Butcher table: on a 4-unknown model
// SUNDIALS' generic N_Vector operations cost about 15 times the right-hand side per step
// (12,960 instructions per step on the odd block, 842 of them the model), where odeint's
// algebra on a std::array is unrolled at compile time. Integrator (integrate.cpp) drives it
// exactly like CVODE and ARKODE: advance to an output time or to the first event before it,
// then the run loop's checks, observer and recorder; the events are located on the
// Dormand-Prince interpolant by Boost.Math's TOMS 748 bracketing solver.
//
// Internal to the engine: integrate.cpp is its only user.
#pragma once

#include "model.hpp"

#include <cstddef>
#include <memory>
#include <span>

namespace oddsweep::detail {

/// Largest state size given a fixed-size (std::array) state; method `auto` takes this
/// integrator for non-stiff models up to this size.
inline constexpr std::size_t kOdeintFixedSizeMax = 8;

class OdeintStepper {
 public:
  enum class Reached { output, event, step_budget };

  virtual ~OdeintStepper() = default;
  virtual std::size_t size() const = 0;
  /// Starts a run of `model` at t = 0 from y0, with its event functions (`directions` as in
  /// EventSpec) or none.
  virtual void start(const Model& model, std::span<const double> y0, std::size_t events,
                     std::span<const int> directions) = 0;
  /// Steps until tout (<= t_end) is covered, or to the first event at or before tout; writes
  /// the state at the time reached into y and the time into t. Model exceptions propagate;
  /// odeint's step-size failure throws IntegrationError.
  virtual Reached advance(double tout, std::span<double> y, double& t) = 0;
  /// After Reached::event: +1 / -1 for each event that rose / fell through zero there, else 0.
  virtual void events_found(std::span<int> found) const = 0;
  virtual long steps() const = 0;
  virtual long rhs_evaluations() const = 0;
  virtual long event_evaluations() const = 0;
};

/// A stepper for state size n at the settings' tolerances, t_end and step budget.
std::unique_ptr<OdeintStepper> make_odeint_dopri5(std::size_t n,
                                                  const IntegratorSettings& settings);

}  // namespace oddsweep::detail
