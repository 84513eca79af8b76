#include "sweep_jobs.hpp"

#include "error.hpp"
#include "integrate.hpp"
#include "plan.hpp"
#include "register.hpp"

#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace oddsweep::bench {

namespace {

/// A double as JSON: shortest round-trip text is not needed, 17 digits always round-trip.
std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", x);
  return text;
}

std::string json_array(const std::vector<double>& values) {
  std::string out = "[";
  for (std::size_t k = 0; k < values.size(); ++k) {
    out += (k ? ", " : "") + json_number(values[k]);
  }
  return out + "]";
}

std::string json_names(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t k = 0; k < names.size(); ++k) out += (k ? ", \"" : "\"") + names[k] + "\"";
  return out + "]";
}

/// User plus system time of every thread of this process, s.
double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& tv) {
    return static_cast<double>(tv.tv_sec) + 1e-6 * static_cast<double>(tv.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

}  // namespace

SweepJobs::SweepJobs(const BenchOptions& options) {
  studies::register_models(registry_);
  study_ = parse_study(options.study_path, registry_);
  model_ = &registry_.find(study_.model);
  settings_ = study_.integrator;
  if (options.rtol) settings_.rtol = *options.rtol;
  if (options.atol) settings_.atol = *options.atol;

  const Plan plan(study_, *model_);
  if (options.jobs.empty()) {
    for (std::uint64_t i = 0; i < plan.job_count(); ++i) indices_.push_back(i);
  } else {
    indices_ = options.jobs;
  }
  ParameterResolver resolver(study_, *model_);
  for (const std::uint64_t i : indices_) {
    if (i >= plan.job_count()) {
      throw StudyError("--jobs: job " + std::to_string(i) + " is not in the study (" +
                       std::to_string(plan.job_count()) + " jobs)");
    }
    axis_values_.push_back(plan.axis_values(i));
    parameters_.push_back(resolver.resolve(axis_values_.back()));
  }
  // The grid of Integrator::run: t = k sample_dt (computed, never accumulated) below t_end.
  for (long k = 0; static_cast<double>(k) * settings_.sample_dt < settings_.t_end; ++k) {
    sample_times_.push_back(static_cast<double>(k) * settings_.sample_dt);
  }
  sample_times_.push_back(settings_.t_end);
}

std::unique_ptr<Model> SweepJobs::create(std::size_t i) const {
  return model_->create(ParameterValues(model_->parameters, parameters_[i]));
}

std::string SweepJobs::describe() const {
  std::vector<std::string> parameter_names, axis_names;
  for (const auto& p : model_->parameters) parameter_names.push_back(p.name);
  for (const auto& a : study_.axes) axis_names.push_back(a.name);
  std::ostringstream out;
  out << "{\"model\": \"" << model_->name << "\", \"parameters\": " << json_names(parameter_names)
      << ", \"axes\": " << json_names(axis_names) << ",\n \"integrator\": {\"method\": \""
      << method_name(settings_.method) << "\", \"rtol\": " << json_number(settings_.rtol)
      << ", \"atol\": " << json_number(settings_.atol)
      << ", \"t_end\": " << json_number(settings_.t_end)
      << ", \"sample_dt\": " << json_number(settings_.sample_dt)
      << ", \"max_steps\": " << settings_.max_steps << "},\n \"jobs\": [";
  for (std::size_t k = 0; k < indices_.size(); ++k) {
    out << (k ? ",\n  " : "\n  ") << "{\"index\": " << indices_[k]
        << ", \"axis_values\": " << json_array(axis_values_[k])
        << ", \"values\": " << json_array(parameters_[k]) << "}";
  }
  out << "]}";
  return out.str();
}

namespace {

/// Runs the jobs on prebuilt solvers (one per thread) and prints the report.
int run_timed(const std::string& method, const SweepJobs& jobs, const BenchOptions& options,
              std::vector<std::unique_ptr<JobSolver>>& solvers) {
  const auto count = static_cast<std::int64_t>(jobs.indices().size());
  const std::size_t observables = jobs.model().observables.size();
  std::vector<JobOutcome> outcomes(jobs.indices().size());
  std::vector<std::vector<double>> final_states(jobs.indices().size(),
                                                std::vector<double>(jobs.create(0)->state_size()));
  const auto wall_start = std::chrono::steady_clock::now();
  const double cpu_start = cpu_seconds();
#pragma omp parallel num_threads(static_cast <int>(solvers.size()))
  {
    JobSolver& solver = *solvers[static_cast<std::size_t>(omp_get_thread_num())];
    std::vector<double> values(observables);
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t k = 0; k < count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      try {
        const std::unique_ptr<Model> model = jobs.create(i);
        const std::unique_ptr<Observer> observer = model->observer();
        outcomes[i] = solver.run(*model, *observer, jobs.sample_times(), final_states[i]);
        observer->finish(values);
      } catch (const std::exception&) {
        outcomes[i].ok = false;  // counted below; a benchmark of failing jobs is void
      }
    }
  }
  const double cpu = cpu_seconds() - cpu_start;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  long steps = 0, rhs = 0, failed = 0;
  for (const auto& o : outcomes) {
    steps += o.steps;
    rhs += o.rhs_evaluations;
    failed += !o.ok;
  }
  std::string finals;
  for (const std::uint64_t job : options.final_jobs) {
    std::size_t i = 0;
    while (i < jobs.indices().size() && jobs.indices()[i] != job) ++i;
    if (i == jobs.indices().size()) {
      throw StudyError("--final: job " + std::to_string(job) + " is not among the jobs run");
    }
    finals += (finals.empty() ? "\"" : ", \"") + std::to_string(job) +
              "\": " + json_array(final_states[i]);
  }
  std::printf(
      "{\"method\": \"%s\", \"threads\": %zu, \"jobs\": %lld, \"failed\": %ld, "
      "\"seconds\": %s, \"cpu_seconds\": %s, \"steps\": %ld, \"rhs_evaluations\": %ld, "
      "\"final_states\": {%s}}\n",
      method.c_str(), solvers.size(), static_cast<long long>(count), failed,
      json_number(wall).c_str(), json_number(cpu).c_str(), steps, rhs, finals.c_str());
  return failed == 0 ? 0 : 1;
}

}  // namespace

void require_method(const IntegratorSettings& settings, Method method) {
  // `auto` on a small non-stiff model is an explicit Dormand-Prince 5(4) too (odeint_dopri5);
  // run_bench.py compares such a study with this benchmark's method run by the engine.
  if (settings.method != method && settings.method != Method::automatic) {
    throw IntegrationError(std::string("this benchmark reproduces the engine's ") +
                           method_name(method) + " path; the study integrates with " +
                           method_name(settings.method));
  }
}

int bench_main(int argc, char** argv, const BenchProgram& program) {
  CLI::App app{program.description, program.name};
  BenchOptions options;
  app.add_option("study", options.study_path, "study file (YAML)")->required();
  app.add_option("--threads", options.threads, "OpenMP threads")->check(CLI::PositiveNumber);
  app.add_option("--jobs", options.jobs, "job indices to run (default: every job)")->delimiter(',');
  app.add_option("--final", options.final_jobs, "report y(t_end) of these jobs")->delimiter(',');
  app.add_option("--rtol", options.rtol, "relative tolerance (default: the study's)");
  app.add_option("--atol", options.atol, "absolute tolerance (default: the study's)");
  app.add_flag("--describe", options.describe,
               "print the resolved jobs as JSON instead of running them");
  if (program.add_options) program.add_options(app);
  CLI11_PARSE(app, argc, argv);
  try {
    const SweepJobs jobs(options);
    if (options.describe) {
      std::printf("%s\n", jobs.describe().c_str());
      return 0;
    }
    std::vector<std::unique_ptr<JobSolver>> solvers;
    for (int t = 0; t < options.threads; ++t) solvers.push_back(program.make_solver(jobs));
    return run_timed(program.name, jobs, options, solvers);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program.name.c_str(), e.what());
    return 2;
  }
}

}  // namespace oddsweep::bench
