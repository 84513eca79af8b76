// bench_bare_sundials: the sweep as a hand-written ARKODE loop, without the engine.
//
// The engine integrates an `arkode_erk` study with ERKStep and the Dormand-Prince 5(4) table
// (ARKODE_DORMAND_PRINCE_7_4_5), scalar tolerances rtol/atol, the study's max_steps, a stop
// time at t_end, one ERKStepEvolve(ARK_NORMAL) per sample time (ARKODE steps freely and
// interpolates to each output time), and one ERKStep memory per thread reinitialised for
// every job. This loop makes exactly those calls, so it takes the same steps and reaches the
// same y(t_end) bit for bit; whatever `oddsweep run` spends beyond it is engine overhead
// (parameter expressions, result rows, journal, HDF5, checks between output times).
//
// The right-hand side is the registered model's own Model::rhs, reached through the same
// virtual interface the engine uses, and every sample goes to the model's Observer: the
// physics and its online reductions cost the same on both sides, so the comparison isolates
// the engine. (A hand-inlined RHS without observer would also measure the model interface
// and the observables, which are not engine overhead; bench/README.md says more.)
//
// `--fused-vector-ops` turns on SUNDIALS' fused N_Vector operations (one call and one loop for
// a linear combination of many vectors, instead of a chain of pairwise N_VLinearSum calls),
// which the engine leaves off: it measures what enabling them in engine/integrate/integrate.cpp
// would save. At a tight tolerance (rtol 1e-13) this loop is also scripts/bench's reference.
//
//   bench_bare_sundials STUDY [--threads N] [--jobs i,j] [--final i,j] [--rtol R] [--atol A]
//                             [--fused-vector-ops] [--describe]
#include "sweep_jobs.hpp"

#include "error.hpp"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <memory>
#include <string>

namespace {

using oddsweep::IntegrationError;
using oddsweep::bench::JobOutcome;

/// Frees whichever SUNDIALS handle a unique_ptr owns.
struct SundialsFree {
  void operator()(SUNContext context) const { SUNContext_Free(&context); }
  void operator()(N_Vector vector) const { N_VDestroy(vector); }
  void operator()(void* erk) const { ERKStepFree(&erk); }
};
template <class Handle>
using Owned = std::unique_ptr<std::remove_pointer_t<Handle>, SundialsFree>;

void check(int flag, const char* what) {
  if (flag < 0) {
    throw IntegrationError(std::string(what) + " failed (flag " + std::to_string(flag) + ")");
  }
}

class BareErkLoop final : public oddsweep::bench::JobSolver {
 public:
  BareErkLoop(const oddsweep::IntegratorSettings& settings, bool fused_vector_ops)
      : settings_(settings), fused_vector_ops_(fused_vector_ops) {
    SUNContext context = nullptr;
    check(SUNContext_Create(nullptr, &context), "SUNContext_Create");
    context_.reset(context);
  }

  JobOutcome run(const oddsweep::Model& model, oddsweep::Observer& observer,
                 const std::vector<double>& sample_times,
                 std::vector<double>& final_state) override {
    const auto n = static_cast<sunindextype>(model.state_size());
    if (!state_ || N_VGetLength(state_.get()) != n) {
      erk_.reset();
      state_.reset(N_VNew_Serial(n, context_.get()));
      if (!state_) throw IntegrationError("N_VNew_Serial failed");
      check(N_VEnableFusedOps_Serial(state_.get(), fused_vector_ops_), "N_VEnableFusedOps_Serial");
    }
    double* y = N_VGetArrayPointer(state_.get());
    const std::span<double> state{y, static_cast<std::size_t>(n)};
    model.initial_state(state);
    if (erk_) {
      check(ERKStepReInit(erk_.get(), rhs, 0.0, state_.get()), "ERKStepReInit");
    } else {
      erk_.reset(ERKStepCreate(rhs, 0.0, state_.get(), context_.get()));
      if (!erk_) throw IntegrationError("ERKStepCreate failed");
      check(ERKStepSStolerances(erk_.get(), settings_.rtol, settings_.atol), "ERKStepSStolerances");
      check(ERKStepSetMaxNumSteps(erk_.get(), settings_.max_steps), "ERKStepSetMaxNumSteps");
      check(ERKStepSetTableNum(erk_.get(), ARKODE_DORMAND_PRINCE_7_4_5), "ERKStepSetTableNum");
      check(ERKStepSetUserData(erk_.get(), this), "ERKStepSetUserData");
    }
    model_ = &model;
    size_ = static_cast<std::size_t>(n);
    // ReInit forgets the stop time (SUNDIALS 6.4.1): set it for every job, as the engine does.
    check(ERKStepSetStopTime(erk_.get(), settings_.t_end), "ERKStepSetStopTime");

    JobOutcome outcome;
    bool window_open = observer.sample(sample_times.front(), state);
    double t = 0.0;
    for (std::size_t k = 1; window_open && k < sample_times.size(); ++k) {
      if (ERKStepEvolve(erk_.get(), sample_times[k], state_.get(), &t, ARK_NORMAL) < 0) {
        return outcome;  // not ok
      }
      window_open = observer.sample(t, state);
    }
    std::copy(state.begin(), state.end(), final_state.begin());
    ERKStepGetNumSteps(erk_.get(), &outcome.steps);
    ERKStepGetNumRhsEvals(erk_.get(), &outcome.rhs_evaluations);
    outcome.ok = true;
    return outcome;
  }

 private:
  static int rhs(double t, N_Vector y, N_Vector ydot, void* user) {
    const auto& self = *static_cast<const BareErkLoop*>(user);
    self.model_->rhs(t, {N_VGetArrayPointer(y), self.size_},
                     {N_VGetArrayPointer(ydot), self.size_});
    return 0;
  }

  oddsweep::IntegratorSettings settings_;
  bool fused_vector_ops_;
  const oddsweep::Model* model_ = nullptr;  ///< the job being integrated (read by rhs)
  std::size_t size_ = 0;
  Owned<SUNContext> context_;
  Owned<N_Vector> state_;
  Owned<void*> erk_;
};

}  // namespace

int main(int argc, char** argv) {
  oddsweep::bench::BenchProgram program;
  program.name = "bare_sundials";
  program.description = "The sweep as a hand-written ARKODE ERKStep loop, without the engine";
  bool fused_vector_ops = false;
  program.add_options = [&](CLI::App& app) {
    app.add_flag("--fused-vector-ops", fused_vector_ops,
                 "enable N_Vector fused operations (the engine leaves them off, the default)");
  };
  program.make_solver = [&](const oddsweep::bench::SweepJobs& jobs) {
    oddsweep::bench::require_method(jobs.settings(), oddsweep::Method::arkode_erk);
    return std::make_unique<BareErkLoop>(jobs.settings(), fused_vector_ops);
  };
  return oddsweep::bench::bench_main(argc, argv, program);
}
