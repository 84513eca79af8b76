// Integrators: RAII owners of SUNDIALS state (context, vectors, CVODE/ARKODE memory, matrix,
// linear solver), configured once per thread and reinitialised for each job.
//
// One run integrates y' = f(t, y) from 0 to t_end (or a terminal event), stopping at every
// sample time t_k = k sample_dt to hand the state to the model's Observer, and at every record
// time for recorded series. Failures (a SUNDIALS error flag, the step budget, a non-finite
// state) become a JobStatus with a message; they never escape as exceptions from run().
#pragma once

#include "integrator_names.hpp"
#include "job_result.hpp"
#include "model.hpp"
#include "registry.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace oddsweep {

class Integrator {
 public:
  explicit Integrator(const IntegratorSettings& settings);
  ~Integrator();
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  /// Integrates one model instance. Reuses SUNDIALS memory when the state size and solver
  /// kind match the previous run (ReInit), and rebuilds it otherwise.
  RunResult run(const Model& model, const ModelInfo& info, bool record_series);

  const IntegratorSettings& settings() const;

  /// Polled between output times; when it returns true the run ends with status interrupted.
  using AbandonCheck = bool (*)();
  void set_abandon_check(AbandonCheck check);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oddsweep
