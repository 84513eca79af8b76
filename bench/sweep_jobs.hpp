// What the C++ benchmarks share: the jobs of a study, resolved by the engine before any clock
// starts, and the timed loop that runs them on OpenMP threads.
//
// A benchmark measures an integration loop, not the engine. So the study file is read, its
// plan expanded and every job's parameters resolved once, up front, by the engine itself
// (parse_study, Plan, ParameterResolver: the parameters are bit for bit those of `oddsweep
// run`); the model is the registered one (studies::register_models), so no physics is copied.
// Inside the clock a job is only what a hand-written sweep would do: build the model instance
// from its parameter values, integrate it with the benchmark's own loop (a JobSolver), and
// hand every sample to the model's Observer, the online reduction `oddsweep run` also pays
// for. Threads take jobs dynamically, one at a time, as the engine's scheduler does.
//
// Every benchmark executable prints one JSON object on stdout (bench/README.md lists its
// fields); scripts/bench collects them into its table.
#pragma once

#include "model.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace oddsweep::bench {

/// The command line every benchmark executable accepts.
struct BenchOptions {
  std::string study_path;
  int threads = 1;
  std::vector<std::uint64_t> jobs;        ///< job indices to run; empty: every job
  std::vector<std::uint64_t> final_jobs;  ///< report the state at t_end of these jobs
  std::optional<double> rtol, atol;       ///< override the study's tolerances
  bool describe = false;                  ///< print the resolved jobs instead of running them
};

/// One job's outcome as a benchmark loop reports it.
struct JobOutcome {
  bool ok = false;
  long steps = 0;  ///< accepted steps
  long rhs_evaluations = 0;
};

/// The jobs of a study, resolved.
class SweepJobs {
 public:
  explicit SweepJobs(const BenchOptions& options);

  const ModelInfo& model() const { return *model_; }
  /// The study's integrator settings, with the command line's tolerances.
  const IntegratorSettings& settings() const { return settings_; }
  const std::vector<std::uint64_t>& indices() const { return indices_; }
  /// The engine's sample grid: k sample_dt while below t_end, then t_end.
  const std::vector<double>& sample_times() const { return sample_times_; }
  /// A fresh model instance for the i-th selected job.
  std::unique_ptr<Model> create(std::size_t i) const;
  /// The resolved jobs as JSON: parameter names, values per job, settings, axis values.
  std::string describe() const;

 private:
  ModelRegistry registry_;
  Study study_;
  const ModelInfo* model_ = nullptr;
  IntegratorSettings settings_;
  std::vector<std::uint64_t> indices_;
  std::vector<std::vector<double>> axis_values_;
  std::vector<std::vector<double>> parameters_;
  std::vector<double> sample_times_;
};

/// One thread's integration loop: built once per thread, reused for every job (as the
/// engine reuses its per-thread Integrator).
class JobSolver {
 public:
  virtual ~JobSolver() = default;
  /// Integrates `model` from its initial state to t_end, handing the state at every sample
  /// time to `observer`; leaves y(t_end) in `final_state`.
  virtual JobOutcome run(const Model& model, Observer& observer,
                         const std::vector<double>& sample_times,
                         std::vector<double>& final_state) = 0;
};

/// A benchmark executable: its name (the "method" of its report), its own options and how
/// it builds one thread's solver.
struct BenchProgram {
  std::string name;
  std::string description;
  std::function<void(CLI::App&)> add_options;
  std::function<std::unique_ptr<JobSolver>(const SweepJobs&)> make_solver;
};

/// Throws IntegrationError unless the study integrates with `method` or `auto`: each
/// benchmark reproduces one path of the engine.
void require_method(const IntegratorSettings& settings, Method method);

/// The whole main() of a benchmark executable: parses the command line, then describes the
/// jobs or runs them on `--threads` threads and prints the JSON report. Exit code 0 when
/// every job succeeded, 1 when some failed, 2 on a bad command line or study.
int bench_main(int argc, char** argv, const BenchProgram& program);

}  // namespace oddsweep::bench
