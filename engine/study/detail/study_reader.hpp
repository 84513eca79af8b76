// The study reader's state and its schema's key lists, shared by study_reader.cpp (the
// study), calibration_block.cpp (the calibrate block and its data file) and orbit_block.cpp.
#pragma once

#include "axes.hpp"
#include "registry.hpp"
#include "study.hpp"
#include "yaml_read.hpp"

#include <muParser.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

namespace oddsweep::study_reading {

inline const std::vector<std::string> kTopKeys = {
    "study",   "model",  "description", "constants",   "parameters", "sweep",     "combine",
    "derived", "units",  "integrator",  "observables", "record",     "threshold", "calibrate",
    "refine",  "sample", "output",      "orbit",       "lyapunov"};
inline const std::vector<std::string> kIntegratorKeys = {
    "method", "linear_solver", "rtol", "atol", "t_end", "max_steps", "sample_dt", "record_dt"};
inline const std::vector<std::string> kSpacingKeys = {"linspace", "logspace", "range"};
inline const std::vector<std::string> kCombineNames = {"product", "zip"};
inline const std::vector<std::string> kRecordKeys = {"jobs", "series"};
inline const std::vector<std::string> kThresholdKeys = {
    "parameter", "bracket", "criterion",   "observable",
    "level",     "xtol",    "scan_points", "max_evaluations"};
inline const std::vector<std::string> kCriterionNames = {"growth_rate", "observable"};
inline const std::vector<std::string> kRefineKeys = {"observable", "criterion", "tolerance",
                                                     "axes",       "depth",     "max_jobs"};
inline const std::vector<std::string> kCalibrateKeys = {"parameters", "targets",         "data",
                                                        "loss",       "algorithm",       "xtol_rel",
                                                        "ftol_abs",   "max_evaluations", "apply"};
inline const std::vector<std::string> kSampleKeys = {
    "inputs", "method", "design", "size", "seed", "quantiles", "bootstrap", "confidence"};
inline const std::vector<std::string> kSampleMethodNames = {"random", "lhs", "sobol", "halton"};
inline const std::vector<std::string> kSampleDesignNames = {"plain", "saltelli"};
inline const std::vector<std::string> kDistributionNames = {"uniform", "normal", "truncated_normal",
                                                            "lognormal"};
inline const std::vector<std::string> kCalibratedKeys = {"bounds", "start"};
inline const std::vector<std::string> kTargetKeys = {"observable", "value", "sigma", "at"};
inline const std::vector<std::string> kLossNames = {"least_squares", "absolute"};
/// Columns of a calibration data file that are not symbols.
inline const std::vector<std::string> kDataColumns = {"observable", "value", "sigma"};
/// Names the results file gives its own datasets and dimensions (store.hpp): a constant or a
/// pseudo axis, which becomes a dataset of that file, may not take them.
inline const std::vector<std::string> kReservedNames = {
    "job",    "status",      "message",      "solver_steps", "row_checksum", "rtol",
    "atol",   "max_steps",   "series",       "threshold",    "calibration",  "provenance",
    "sample", "sensitivity", "sample_block", "sample_base",  "orbit",        "lyapunov"};

/// Location of a parsed name in an expression, 0-based (the first standalone occurrence).
inline std::size_t find_symbol(const std::string& expression, const std::string& name) {
  for (std::size_t at = expression.find(name); at != std::string::npos;
       at = expression.find(name, at + 1)) {
    const bool starts = at == 0 || !is_identifier_char(expression[at - 1]);
    const std::size_t after = at + name.size();
    if (starts && (after == expression.size() || !is_identifier_char(expression[after]))) return at;
  }
  return 0;
}

// ---- the reader ---------------------------------------------------------------------------

constexpr Method kMethods[] = {Method::automatic,  Method::cvode_bdf,   Method::cvode_adams,
                               Method::arkode_erk, Method::arkode_dirk, Method::odeint_dopri5};
constexpr LinearSolver kLinearSolvers[] = {LinearSolver::automatic, LinearSolver::dense,
                                           LinearSolver::sparse};

template <class Enum, std::size_t N>
std::vector<std::string> enum_names(const Enum (&values)[N], const char* (*name)(Enum)) {
  std::vector<std::string> names;
  for (const Enum value : values) names.emplace_back(name(value));
  return names;
}

/// The longest study name: "<name>.shard-<i>.h5.journal" and the Slurm scripts' names stay
/// within the 255 bytes a file name may have.
constexpr std::size_t kMaxStudyName = 200;

class StudyReader {
 public:
  StudyReader(const std::string& file, const ModelRegistry& registry)
      : file_(file), registry_(registry) {}

  /// Reads once: the study is moved out.
  Study read(const std::string& contents) &&;

 private:
  void read_header(const Map& top);
  void read_constants(const Map& top);
  void read_parameters(const Map& top);
  void read_sweep(const Map& top);
  void read_combine(const Map& top);
  void read_derived(const Map& top);
  void require_pseudo_parameters_used() const;
  void read_units(const Map& top);
  void read_integrator(const Map& top);
  void read_record(const Map& top);
  /// Refuses a recorded job's series beyond kMaxSamplesPerJob rows or
  /// kMaxRecordedNumbersPerJob numbers, at record_dt (or the record block).
  void check_recorded_size(const Map& top, const Entry& record) const;
  /// The times a job visits on a grid of step `dt`: 0, dt, 2 dt, ... and t_end.
  static double samples_per_job(double t_end, double dt);
  /// A count for a message ("1e+12"; "more than 1e308" when it overflows a double).
  static std::string count_text(double count);
  void read_threshold(const Map& top);
  void read_calibrate(const Map& top);
  void read_refine(const Map& top);
  /// The `orbit:` block (orbit_block.cpp).
  void read_orbit(const Map& top);
  void read_lyapunov(const Map& top);
  void read_output(const Map& top);
  /// The sample block (sample_block.cpp), after the sweep and before the derived expressions,
  /// which may use its pseudo-parameters.
  void read_sample(const Map& top);
  Distribution read_distribution(const Entry& input, const ParameterSpec* parameter) const;
  /// Builds the model at the fixed values and at the extremes of every axis, after the
  /// derived expressions, so that what a job would reject is refused before any job.
  void check_model_accepts(const Map& top) const;
  CalibrationParameter read_calibrated(const Entry& entry) const;
  CalibrationTarget read_target(const Located& at) const;
  void read_target_data(const Located& at, CalibrationSpec& spec) const;
  /// Why `name` cannot be a condition of a calibration target (empty when it can), and, for a
  /// model parameter, why `value` is not allowed for it.
  std::string condition_problem(const std::string& name) const;
  std::string condition_value_problem(const std::string& name, double value) const;

  std::vector<double> axis_values(const Located& spec) const;
  void check_new_symbol(const Located& key, const std::string& name) const;
  /// Refuses a former name of a model parameter, naming the current one.
  void refuse_former_name(const Located& key, const std::string& name) const;
  void check_parameter_values(const Located& spec, const ParameterSpec& parameter,
                              const std::vector<double>& values) const;
  /// "fixed under parameters (line 4)", "swept (line 9)", ...: where a name was declared.
  std::string declared_as(const std::string& name) const;
  /// The symbols an expression uses with their 0-based positions, in order of appearance.
  std::vector<std::pair<std::string, std::size_t>> used_symbols(const Located& at,
                                                                const std::string& expression);
  std::string model_phrase() const { return "model '" + model_->name + "'"; }

  const std::string& file_;
  const ModelRegistry& registry_;
  const ModelInfo* model_ = nullptr;
  Study study_;
  mu::Parser expression_parser_;
  // The key that declared each name, for "also ... (line L)" and the unused-name check.
  std::map<std::string, Located> fixed_, constants_, axes_, derived_, calibrated_;
  /// The sample's inputs (also in axes_: a job sets them as it sets an axis).
  std::map<std::string, Located> sampled_;
  std::vector<std::string> pseudo_axes_;
  std::set<std::string> used_by_derived_;
  std::uint64_t job_count_ = 1;
};

}  // namespace oddsweep::study_reading
