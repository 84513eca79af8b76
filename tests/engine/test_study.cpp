// Study files: every malformed study is rejected with its exact message, and a valid one
// becomes exactly the Study it describes (defaults applied, file order kept, text and hash
// kept). Models come from study_test_models.hpp, never from studies/.
#include "error.hpp"
#include "safe_file.hpp"
#include "study.hpp"
#include "study_test_models.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

namespace oddsweep {
namespace {

const std::string kMalformedDir = ODDSWEEP_SOURCE_DIR "/tests/data/malformed/";
const std::string kGoodDir = ODDSWEEP_SOURCE_DIR "/tests/data/good/";

/// The message parse_study raises for a file, or "" when it parses.
std::string error_of(const std::string& path, const ModelRegistry& registry) {
  try {
    parse_study(path, registry);
  } catch (const StudyError& error) {
    return error.what();
  }
  return "";
}

std::string error_of_text(const std::string& text, const ModelRegistry& registry) {
  try {
    parse_study_text(text, "inline.yaml", registry);
  } catch (const StudyError& error) {
    return error.what();
  }
  return "";
}

struct Malformed {
  const char* file;
  const char* message;  ///< after "DIR/file"
};

// One row per file in tests/data/malformed/: ":LINE:COLUMN: key.path: what is wrong".
const Malformed kMalformed[] = {
    {"calibrate_apply_not_boolean.yaml",
     ":7:10: calibrate.apply: expected true or false, got 'yes'"},
    {"calibrate_at_calibrated.yaml",
     ":8:48: calibrate.targets[0].at.kappa: is calibrated (line 6): its value comes from the fit"},
    {"calibrate_at_unknown.yaml",
     ":8:48: calibrate.targets[0].at.kapa: is not a symbol of the study (symbols: Gamma, I, "
     "kappa_a, N)"},
    {"calibrate_bounds_outside_model.yaml",
     ":6:21: calibrate.parameters.kappa_a[1]: 2 is outside the bounds [-1, 1]"},
    {"calibrate_bounds_reversed.yaml",
     ":6:21: calibrate.parameters.kappa.bounds: needs lower < upper, got [2, 1]"},
    {"calibrate_default_start_outside.yaml",
     ":6:5: calibrate.parameters.kappa: starts at its value in the study, 1 (the model's "
     "default), which is outside the bounds [2, 3]: give a start"},
    {"calibrate_derived_parameter.yaml",
     ":10:5: calibrate.parameters.kappa_a: is derived (line 7): calibrate a symbol it is "
     "derived from"},
    {"calibrate_integer_parameter.yaml",
     ":6:5: calibrate.parameters.N: is an integer parameter: a calibration needs a continuous "
     "one"},
    {"calibrate_missing_parameters.yaml",
     ":5:3: calibrate.parameters: required key is missing (the symbols fitted, each with its "
     "bounds)"},
    {"calibrate_no_targets.yaml",
     ":5:3: calibrate: needs targets, a data file or both (what the fit should reproduce)"},
    {"calibrate_sigma_nonpositive.yaml",
     ":7:50: calibrate.targets[0].sigma: must be positive, got 0"},
    {"calibrate_start_outside.yaml",
     ":6:36: calibrate.parameters.kappa.start: 3 is outside the bounds [1, 2] of the fit"},
    {"calibrate_swept_parameter.yaml",
     ":8:5: calibrate.parameters.kappa: is swept (line 5): the sweep sets it in every job, so a "
     "fitted value could not be applied (set it per target with at)"},
    {"calibrate_target_missing_axis.yaml",
     ":9:7: calibrate.targets[0]: sets no value for the swept axis Gamma (add it under at: each "
     "target is one run of the model)"},
    {"calibrate_target_observable.yaml",
     ":7:20: calibrate.targets[0].observable: 'period' is not one of the observables of model "
     "'toy' (observables: amplitude, frequency)"},
    {"calibrate_underdetermined.yaml",
     ":5:3: calibrate: 2 symbols are fitted to 1 target(s): the fit would be underdetermined "
     "(give at least one target per fitted symbol)"},
    {"calibrate_unknown_algorithm.yaml",
     ":7:14: calibrate.algorithm: unknown value 'LN_COBYLA': did you mean 'LN_BOBYQA'? (allowed: "
     "LN_BOBYQA, LN_NELDERMEAD, "
     "LN_SBPLX)"},
    {"calibrate_unknown_key.yaml",
     ":7:3: calibrate.tolerance: unknown key (allowed: parameters, targets, data, loss, "
     "algorithm, xtol_rel, ftol_abs, max_evaluations, apply)"},
    {"calibrate_unknown_parameter.yaml",
     ":10:5: calibrate.parameters.Qq: unknown symbol: did you mean 'Q'? (calibratable: kappa, I, "
     "kappa_a, Q)"},
    {"constant_shadows_parameter.yaml",
     ":5:3: constants.kappa: is a parameter of model 'toy': a constant may not shadow it (fix "
     "model parameters under parameters)"},
    {"constant_swept.yaml",
     ":7:3: sweep.xi: is also a constant (line 5), whose value the sweep would override: remove "
     "one of the two"},
    {"derived_and_swept.yaml",
     ":8:3: derived.kappa_a: is also swept (line 6): a parameter is fixed, swept or derived, "
     "only one of these"},
    {"derived_not_parameter.yaml",
     ":8:3: derived.omega: not a parameter of model 'toy': only model parameters are derived "
     "(parameters: kappa, Gamma, I, kappa_a, N)"},
    {"derived_parse_error.yaml",
     ":7:12: derived.kappa_a: \"xi * Gamma * sqrt(kappa / I\" does not parse at its end: "
     "Missing parenthesis"},
    {"derived_unknown_symbol.yaml",
     ":7:12: derived.kappa_a: unknown symbol 'Gama' at character 6 of \"xi * Gama * sqrt(kappa "
     "/ I)\": did you mean 'Gamma'? (symbols: kappa, Gamma, I, N, xi)"},
    {"derived_uses_later.yaml",
     ":7:12: derived.kappa_a: uses Gamma at character 6 of \"xi * Gamma\", which is derived "
     "later (line 8): derived parameters are evaluated in file order"},
    {"duplicate_key.yaml", ":7:3: parameters.kappa: duplicate key (first given at line 5)"},
    {"duplicate_list_value.yaml",
     ":5:22: sweep.kappa[3]: 1 is listed twice (first as value 2): an axis takes each value "
     "once"},
    {"empty_list.yaml", ":5:10: sweep.kappa: empty list: an axis needs at least one value"},
    {"empty_value.yaml", ":5:3: integrator.rtol: expected a number, got no value"},
    {"generated_not_integer.yaml",
     ":5:6: sweep.N: generates 2.5 (value 2 of 3), which is not an integer"},
    {"linspace_fractional_count.yaml",
     ":5:28: sweep.kappa.linspace[2]: expected an integer, got 2.5"},
    {"linspace_no_values.yaml",
     ":6:22: sweep.kappa.linspace[2]: n = 0 gives no values; n must be at least 1"},
    {"linspace_reversed.yaml",
     ":5:21: sweep.kappa.linspace: reversed linspace: a = 2 > b = 1; swap a and b (generated "
     "sweeps ascend; a list may take any order)"},
    {"logspace_overflow.yaml",
     ":5:21: sweep.kappa.logspace: 10^a to 10^b leaves the range of a double (normal doubles "
     "span about 1e-307 to 1e308)"},
    {"map_for_list.yaml", ":6:15: sweep.kappa.linspace: expected a list, got a map"},
    {"missing_model.yaml",
     ":2:1: model: required key is missing (the registered name of the model)"},
    {"misspelt_axis.yaml",
     ":5:3: sweep.Gama: is neither a parameter of model 'toy' nor used by a derived expression "
     "(parameters: kappa, Gamma, I, kappa_a, N)"},
    {"non_finite.yaml",
     ":5:10: parameters.kappa: .inf is not finite (every number in a study must be finite)"},
    {"nonpositive_tolerance.yaml", ":5:9: integrator.rtol: must be positive, got 0"},
    {"not_a_map.yaml",
     ":2:1: expected a map with the keys study, model, description, constants, parameters, "
     "sweep, combine, derived, units, integrator, observables, record, threshold, calibrate, "
     "refine, "
     "sample, output, orbit, lyapunov, got a list"},
    {"parameter_not_integer.yaml", ":5:6: parameters.N: 2.5 is not an integer"},
    {"parameter_out_of_bounds.yaml",
     ":5:12: parameters.kappa_a: 1.5 is outside the bounds [-1, 1]"},
    {"quoted_number.yaml",
     ":5:9: integrator.atol: expected a number, got the quoted string \"1e-12\" (write numbers "
     "without quotes)"},
    {"range_empty.yaml",
     ":5:18: sweep.Gamma.range: empty range: the stop b = 0.5 is excluded, as in numpy.arange; "
     "use linspace to include it"},
    {"range_negative_step.yaml", ":5:29: sweep.Gamma.range[2]: step must be positive, got -0.1"},
    {"range_reversed.yaml",
     ":5:18: sweep.Gamma.range: reversed range: a = 1 > b = 0.1; swap a and b (generated "
     "sweeps ascend; a list may take any order)"},
    {"record_job_out_of_range.yaml",
     ":8:16: record.jobs[2]: job 6 does not exist (jobs are numbered 0 to 5)"},
    {"record_without_series.yaml", ":4:1: record: model 'bare' has no recordable series"},
    {"sample_dt_exceeds_t_end.yaml", ":6:14: integrator.sample_dt: 2 exceeds t_end = 1"},
    {"string_for_number.yaml", ":5:9: integrator.rtol: expected a number, got 'small'"},
    {"swept_and_fixed.yaml",
     ":8:3: sweep.Gamma: is also fixed under parameters (line 5): a parameter is either fixed "
     "or swept"},
    {"threshold_bracket_out_of_bounds.yaml",
     ":6:19: threshold.bracket[1]: 2 is outside the bounds [-1, 1]"},
    {"threshold_bracket_reversed.yaml",
     ":6:12: threshold.bracket: needs lower < upper, got [2, 0.5]"},
    {"threshold_derived_parameter.yaml",
     ":9:14: threshold.parameter: 'kappa_a' is derived (line 7): search a symbol it is derived "
     "from"},
    {"threshold_growth_rate_observable.yaml",
     ":7:3: threshold.observable: only for criterion: observable (growth_rate crosses zero)"},
    {"threshold_missing_level.yaml",
     ":5:3: threshold.level: required key is missing (for criterion: observable, the crossing "
     "level)"},
    {"two_documents.yaml", ":5:1: a second YAML document starts here; a study file holds one"},
    {"two_spacings.yaml",
     ":5:32: sweep.kappa.range: give one of linspace, logspace, range, not several"},
    {"unknown_combine.yaml", ":6:10: combine: unknown value 'outer' (allowed: product, zip)"},
    {"unknown_integrator_key.yaml",
     ":6:3: integrator.t_final: unknown key (allowed: method, linear_solver, rtol, atol, t_end, "
     "max_steps, sample_dt, record_dt)"},
    {"unknown_method.yaml",
     ":5:11: integrator.method: unknown value 'rk45' (allowed: auto, cvode_bdf, cvode_adams, "
     "arkode_erk, arkode_dirk, odeint_dopri5)"},
    {"unknown_model.yaml",
     ":3:8: model: unknown model 'toyy': did you mean 'toy'? (registered models: bare, toy)"},
    {"unknown_observable.yaml",
     ":4:26: observables[1]: 'period' is not one of the observables of model 'toy' "
     "(observables: amplitude, frequency)"},
    {"unknown_parameter.yaml",
     ":6:3: parameters.kapa: not a parameter of model 'toy': did you mean 'kappa'? (parameters: "
     "kappa, Gamma, I, "
     "kappa_a, N)"},
    {"unknown_top_key.yaml",
     ":4:1: integrater: unknown key: did you mean 'integrator'? (allowed: study, model, "
     "description, constants, "
     "parameters, sweep, combine, derived, units, integrator, observables, record, threshold, "
     "calibrate, refine, sample, output, orbit, lyapunov)"},
    {"refine_unknown_axis.yaml",
     ":9:10: refine.axes[0]: 'I' is not an axis of the sweep (axes: kappa, Gamma)"},
    {"unused_constant.yaml",
     ":6:3: constants.zeta: is not used by any derived expression: a constant is not passed to "
     "the model, so it would change nothing"},
    {"yaml_syntax.yaml", ":6:8: invalid YAML: end of sequence flow not found"},
    {"sample_dt_too_small.yaml",
     ":6:14: integrator.sample_dt: t_end = 1 with sample_dt = 1e-300 gives 1e+300 "
     "samples per job, more than the limit of 10000000 (observers keep every sample): raise "
     "sample_dt"},
    {"t_end_too_many_samples.yaml",
     ":5:10: integrator.t_end: t_end = 1e+06 with sample_dt = 0.05 gives 20000001 "
     "samples per job, more than the limit of 10000000 (observers keep every sample): raise "
     "sample_dt"},
    {"record_dt_too_small.yaml",
     ":6:14: integrator.record_dt: t_end = 1 with record_dt = 1e-12 gives "
     "1000000000001 recorded rows per job, more than the limit of 10000000: raise record_dt"},
    {"max_steps_beyond_exact.yaml",
     ":5:14: integrator.max_steps: must be from 1 to 9007199254740991 (2^53 - 1), "
     "got 9007199254740992"},
    {"max_steps_int64_max.yaml",
     ":5:14: integrator.max_steps: must be from 1 to 9007199254740991 (2^53 - 1), "
     "got 9223372036854775807"},
    {"refine_max_jobs_int64_max.yaml",
     ":8:13: refine.max_jobs: must be from 1 to 10000000 refined jobs, got "
     "9223372036854775807"},
    {"record_job_beyond_integers.yaml",
     ":6:13: record.jobs[1]: job 99999999999999999999 does not exist (jobs are "
     "numbered 0 to 1)"},
    {"linspace_count_beyond_integers.yaml",
     ":4:28: sweep.kappa.linspace[2]: n = 99999999999999999999 exceeds the "
     "limit of 10000000 values per axis"},
    {"too_many_jobs.yaml",
     ":5:3: sweep: the axes give 10000000000 jobs (100000 x 100000), more than the limit "
     "of 1000000000 per study (a run holds a flag per job, and with refine the refined "
     "observable's value): split the study into several, or sweep coarsely and refine"},
    {"derived_long_unknown_symbol.yaml",
     ":5:12: derived.kappa_a: unknown symbol 'Gama' at character 6401 of "
     "\"...a + kappa + kappa + kappa + kappa + kappa + kappa + kappa + kappa + kappa + kappa + "
     "kappa + kappa + Gama\" (an expression of 6404 characters): did you mean 'Gamma'? "
     "(symbols: kappa, Gamma, I, N)"},
    {"derived_long_parse_error.yaml",
     ":5:12: derived.kappa_a: \"...appa + kappa + kappa + kappa + kappa + kappa + "
     "kappa + kappa + kappa + kappa + kappa + kappa + kappa\" (an expression of 6398 "
     "characters) does not parse at its end: Missing parenthesis"},
    {"zip_lengths.yaml",
     ":7:10: combine: zip walks the axes together and needs equal lengths, got kappa: 5, "
     "Gamma: 3"},
};

// Studies whose calibration data file (tests/data/calibration/) is at fault: the message
// points into the data file, "DATA:LINE:COLUMN: calibrate.data[.column]: what is wrong", or, for
// a file that cannot be read or holds no rows, at the study's `data:` key.
struct MalformedData {
  const char* file;     ///< in tests/data/malformed/
  const char* data;     ///< in tests/data/calibration/; "" when the study's key is at fault
  const char* message;  ///< after "DIR/data" (or "DIR/file")
};

const std::string kCalibrationDir = ODDSWEEP_SOURCE_DIR "/tests/data/calibration/";

const MalformedData kMalformedData[] = {
    {"calibrate_data_bad_number.yaml", "bad_number.csv",
     ":4:17: calibrate.data.value: expected a number, got 'abc'"},
    {"calibrate_data_field_count.yaml", "field_count.csv",
     ":3:1: calibrate.data: has 2 fields, the header has 3"},
    {"calibrate_data_missing_axis.yaml", "missing_axis.csv",
     ":1:1: calibrate.data: no column for the swept axis Gamma (each row is one run of the "
     "model: add the column)"},
    {"calibrate_data_no_value_column.yaml", "no_value_column.csv",
     ":1:1: calibrate.data: the header has no column 'value' (columns: kappa_a, observable; a "
     "data file has observable, value, optionally sigma, and one column per symbol set for the "
     "row's run)"},
    {"calibrate_data_out_of_bounds.yaml", "out_of_bounds.csv",
     ":2:1: calibrate.data.kappa_a: 2 is outside the bounds [-1, 1]"},
    {"calibrate_data_sigma_negative.yaml", "sigma_negative.csv",
     ":2:15: calibrate.data.sigma: must be positive, got -1"},
    {"calibrate_data_unknown_column.yaml", "unknown_column.csv",
     ":1:1: calibrate.data: column 'kapa' is not a symbol of the study (symbols: Gamma, I, "
     "kappa_a, N)"},
    {"calibrate_data_unknown_observable.yaml", "unknown_observable.csv",
     ":2:5: calibrate.data.observable: 'period' is not one of the observables of model 'toy' "
     "(observables: amplitude, frequency)"},
    {"calibrate_data_missing.yaml", "",
     ":6:9: calibrate.data: cannot open the data file " ODDSWEEP_SOURCE_DIR
     "/tests/data/calibration/no_such_targets.csv (No such file or directory; a relative path "
     "starts at the study file's folder)"},
    {"calibrate_data_no_rows.yaml", "",
     ":6:9: calibrate.data: the data file " ODDSWEEP_SOURCE_DIR
     "/tests/data/calibration/no_rows.csv holds no target rows (a header line, then one line "
     "per target)"},
};

TEST(MalformedStudy, EachFileGivesItsExactMessage) {
  const ModelRegistry registry = test_models::registry();
  for (const Malformed& bad : kMalformed) {
    const std::string path = kMalformedDir + bad.file;
    EXPECT_EQ(error_of(path, registry), path + bad.message) << bad.file;
  }
}

TEST(MalformedStudy, EachDataFileGivesItsExactMessage) {
  const ModelRegistry registry = test_models::registry();
  for (const MalformedData& bad : kMalformedData) {
    const std::string path = kMalformedDir + bad.file;
    const std::string at = *bad.data ? kCalibrationDir + bad.data : path;
    EXPECT_EQ(error_of(path, registry), at + bad.message) << bad.file;
  }
}

TEST(MalformedStudy, EveryFileOfTheDirectoryIsChecked) {
  std::set<std::string> listed;
  for (const Malformed& bad : kMalformed) listed.insert(bad.file);
  for (const MalformedData& bad : kMalformedData) listed.insert(bad.file);
  std::set<std::string> present;
  for (const auto& entry : std::filesystem::directory_iterator(kMalformedDir)) {
    present.insert(entry.path().filename().string());
  }
  EXPECT_EQ(present, listed);
}

TEST(MalformedStudy, InlineTextsGiveTheirExactMessages) {
  const ModelRegistry registry = test_models::registry();
  const std::string head = "study: s\nmodel: toy\n";
  const std::pair<std::string, std::string> cases[] = {
      {"",
       "inline.yaml:1:1: the file holds no study (expected a map with the keys study, model, "
       "description, constants, parameters, sweep, combine, derived, units, integrator, "
       "observables, record, threshold, calibrate, refine, sample, output, orbit, lyapunov)"},
      {"model: toy\n", "inline.yaml:1:1: study: required key is missing (the name of the study)"},
      {"study: 'my study'\nmodel: toy\n",
       "inline.yaml:1:8: study: 'my study' is not a valid study name: use letters, digits, '_', "
       "'-' and '.', starting with a letter or digit (it names the results file)"},
      {head + "parameters: {kappa: 0x10}\n",
       "inline.yaml:3:21: parameters.kappa: expected a number, got '0x10'"},
      {head + "parameters: {kappa: 1e999}\n",
       "inline.yaml:3:21: parameters.kappa: 1e999 is outside the range of a double"},
      {head + "parameters: {kappa: nan}\n",
       "inline.yaml:3:21: parameters.kappa: nan is not finite (every number in a study must be "
       "finite)"},
      {head + "parameters: {kappa: !!str 2}\n",
       "inline.yaml:3:21: parameters.kappa: expected a number, got a value tagged "
       "tag:yaml.org,2002:str"},
      {head + "sweep:\n  - 1\n", "inline.yaml:4:3: sweep: expected a map, got a list"},
      {head + "sweep:\n  kappa: 3\n",
       "inline.yaml:4:10: sweep.kappa: expected a list of values or a map with one of linspace, "
       "logspace, range, got '3'"},
      {head + "sweep:\n  kappa: {linspace: [1, 2, 1]}\n",
       "inline.yaml:4:21: sweep.kappa.linspace: n = 1 gives only a = 1: set b = a or write the "
       "value as a list"},
      {head + "sweep:\n  kappa: {linspace: [1, 1, 3]}\n",
       "inline.yaml:4:21: sweep.kappa.linspace: a = b = 1 gives 3 equal values: write one value "
       "as a list"},
      {head + "sweep:\n  kappa: {range: [0, 1, 1e-9]}\n",
       "inline.yaml:4:18: sweep.kappa.range: gives 1e+09 values, more than the limit of "
       "10000000 per axis"},
      {head + "sweep:\n  sin: [1]\nderived:\n  kappa: sin\n",
       "inline.yaml:4:3: sweep.sin: is a built-in function of the expression language"},
      {head + "sweep:\n  status: [1]\n",
       "inline.yaml:4:3: sweep.status: is reserved for the results file's own datasets "
       "(reserved: job, status, message, solver_steps, row_checksum, rtol, atol, max_steps, "
       "series, threshold, calibration, provenance, sample, sensitivity, sample_block, "
       "sample_base, orbit, lyapunov)"},
      {head + "sweep:\n  amplitude: [1]\n",
       "inline.yaml:4:3: sweep.amplitude: is an observable of model 'toy': the results file "
       "would hold two datasets of that name"},
      {head + "sweep:\n  xi: [1]\nderived:\n  kappa_a: xi +* 2\n",
       "inline.yaml:6:12: derived.kappa_a: \"xi +* 2\" does not parse at character 5: "
       "Unexpected operator \"*\" found"},
      {head + "sweep:\n  xi: [1]\nderived:\n  kappa_a: kappa_a * xi\n",
       "inline.yaml:6:12: derived.kappa_a: refers to itself at character 1 of \"kappa_a * xi\" "
       "(a derived parameter is computed from other symbols)"},
      {head + "integrator:\n  t_end: 0.01\n",
       "inline.yaml:4:10: integrator.t_end: 0.01 is shorter than the model's sample_dt = 0.05 "
       "(set a smaller sample_dt)"},
      {head + "integrator:\n  max_steps: 0\n",
       "inline.yaml:4:14: integrator.max_steps: must be from 1 to 9007199254740991 (2^53 - 1), "
       "got 0"},
      {head + "observables: []\n",
       "inline.yaml:3:14: observables: empty list (leave the key out to take all observables)"},
      {head + "record:\n  series: [angles]\n",
       "inline.yaml:4:3: record.jobs: required key is missing (the indices of the jobs whose "
       "series are stored)"},
      {head + "record:\n  jobs: [-1]\n",
       "inline.yaml:4:10: record.jobs[0]: job indices start at 0, got -1"},
      {head + "threshold:\n  parameter: N\n  bracket: [1, 2]\n",
       "inline.yaml:4:14: threshold.parameter: 'N' is an integer parameter: a threshold search "
       "needs a continuous one"},
      {head + "threshold:\n  parameter: foo\n  bracket: [1, 2]\n",
       "inline.yaml:4:14: threshold.parameter: unknown symbol 'foo' (searchable: kappa, Gamma, "
       "I, kappa_a)"},
      {head + "threshold:\n  parameter: kappa\n  bracket: [1, 2]\n  scan_points: 1\n",
       "inline.yaml:6:16: threshold.scan_points: must be from 2 to 1000000, got 1"},
      {head + "output: ''\n", "inline.yaml:3:9: output: empty path"},
      {head + "calibrate:\n  parameters: {}\n",
       "inline.yaml:4:15: calibrate.parameters: empty map: name the symbols to fit"},
      {head + "calibrate:\n  parameters: {kappa: 2}\n",
       "inline.yaml:4:23: calibrate.parameters.kappa: expected a map, got '2'"},
      {head + "calibrate:\n  parameters: {kappa: [1, 2]}\n  targets: []\n",
       "inline.yaml:5:12: calibrate.targets: empty list (leave the key out to use only data)"},
      {head + "calibrate:\n  parameters: {kappa: [1, 2]}\n  data: ''\n",
       "inline.yaml:5:9: calibrate.data: empty path"},
      {head + "calibrate:\n  parameters: {kappa: [1, 2]}\n  targets: [{value: 1}]\n",
       "inline.yaml:5:13: calibrate.targets[0].observable: required key is missing (the "
       "observable to match)"},
      {head + "calibrate:\n  parameters: {kappa: [1, 2]}\n"
              "  targets: [{observable: amplitude, value: 1}]\n  ftol_abs: 0\n",
       "inline.yaml:6:13: calibrate.ftol_abs: must be positive, got 0"},
      {head + "calibrate:\n  parameters: {kappa: [1, 2]}\n"
              "  targets: [{observable: amplitude, value: 1}]\n  max_evaluations: 0\n",
       "inline.yaml:6:20: calibrate.max_evaluations: must be from 1 to 1000000, got 0"},
      {head + "calibrate:\n  parameters: {kappa: [1, 2]}\n"
              "  targets: [{observable: amplitude, value: 1}]\n  loss: huber\n",
       "inline.yaml:6:9: calibrate.loss: unknown value 'huber' (allowed: least_squares, "
       "absolute)"},
      {head + "sweep:\n  Gamma: [1]\ncalibrate:\n  parameters: {kappa: [1, 2]}\n"
              "  targets: [{observable: amplitude, value: 1, at: {Gamma: 1, kappa_a: 3}}]\n",
       "inline.yaml:7:71: calibrate.targets[0].at.kappa_a: 3 is outside the bounds [-1, 1]"},
  };
  for (const auto& [text, message] : cases) EXPECT_EQ(error_of_text(text, registry), message);
}

// What a job cannot hold is refused before any work: a recorded job's series beyond 10^8
// numbers (rows t_end / record_dt + 1, each the model's series columns and the time), at the
// limits exactly; integers as written, up to 2^53 - 1 and not one beyond.
TEST(StudyLimits, EachLimitHoldsAtItsValueAndRefusesBeyond) {
  ModelRegistry models;
  ModelInfo wide = test_models::toy_info();
  wide.name = "wide";
  wide.series = {{"angles", "rad", "49 columns", 49}};  // 50 numbers a row with the time
  models.add(wide);
  const std::string head = "study: s\nmodel: wide\nrecord: {jobs: [0]}\n";
  // 2 x 10^6 rows of 50: 10^8 numbers (t_end / record_dt = 1999999 steps, then t_end).
  EXPECT_EQ(
      error_of_text(head + "integrator: {t_end: 1999999, sample_dt: 1, record_dt: 1}\n", models),
      "");
  EXPECT_EQ(
      error_of_text(head + "integrator: {t_end: 2000000, sample_dt: 1, record_dt: 1}\n", models),
      "inline.yaml:4:55: integrator.record_dt: t_end = 2e+06 with record_dt = 1 gives "
      "2000001 recorded rows per job of 50 numbers (the series of model 'wide' and the "
      "time), 100000050 numbers, more than the limit of 100000000 (800 MB) a recorded job "
      "may hold: raise record_dt");
  // Without record_dt in the file, the message points at the record block.
  EXPECT_EQ(error_of_text(head + "integrator: {t_end: 2000000, sample_dt: 1}\n", models),
            "inline.yaml:3:1: record: t_end = 2e+06 with record_dt = 0.1 gives 20000001 recorded "
            "rows per job, more than the limit of 10000000: raise record_dt");
  // Without a record block nothing is recorded, whatever record_dt says.
  EXPECT_EQ(
      error_of_text("study: s\nmodel: wide\nintegrator: {t_end: 1, record_dt: 1e-12}\n", models),
      "");
  // Samples: 10^7 exactly (t_end / sample_dt = 9999999), then one more.
  const ModelRegistry registry = test_models::registry();
  const std::string toy = "study: s\nmodel: toy\n";
  EXPECT_EQ(error_of_text(toy + "integrator: {t_end: 9999999, sample_dt: 1}\n", registry), "");
  EXPECT_EQ(error_of_text(toy + "integrator: {t_end: 10000000, sample_dt: 1}\n", registry),
            "inline.yaml:3:42: integrator.sample_dt: t_end = 1e+07 with sample_dt = 1 gives "
            "10000001 samples per job, more than the limit of 10000000 (observers keep every "
            "sample): raise sample_dt");
  // Integers: 2^53 - 1 is taken, in any spelling of its value; 2^53 is refused as written.
  const Study largest =
      parse_study_text(toy + "integrator: {max_steps: 9007199254740991}\n", "s.yaml", registry);
  EXPECT_EQ(largest.integrator.max_steps, 9007199254740991L);
  EXPECT_EQ(parse_study_text(toy + "integrator: {max_steps: 1.5e3}\n", "s.yaml", registry)
                .integrator.max_steps,
            1500);
  EXPECT_EQ(error_of_text(toy + "integrator: {max_steps: 9.007199254740992e15}\n", registry),
            "inline.yaml:3:25: integrator.max_steps: must be from 1 to 9007199254740991 (2^53 - "
            "1), got 9.007199254740992e15");
  EXPECT_EQ(error_of_text(toy + "integrator: {max_steps: -9223372036854775808}\n", registry),
            "inline.yaml:3:25: integrator.max_steps: must be from 1 to 9007199254740991 (2^53 - "
            "1), got -9223372036854775808");
  // The grid's jobs: 10^9 exactly, then more.
  EXPECT_EQ(error_of_text(toy + "sweep:\n  kappa: {linspace: [1, 2, 1000]}\n"
                                "  Gamma: {linspace: [1, 2, 1000]}\n"
                                "  I: {linspace: [1, 2, 1001]}\n",
                          registry),
            "inline.yaml:4:3: sweep: the axes give 1001000000 jobs (1000 x 1000 x 1001), more "
            "than the limit of 1000000000 per study (a run holds a flag per job, and with refine "
            "the refined observable's value): split the study into several, or sweep coarsely "
            "and refine");
}

// yaml-cpp 0.7.0's LoadAll never returns on a stray ',' outside a flow collection (it loops
// allocating until bad_alloc): each of these must be an error at the comma, at once.
TEST(MalformedStudy, StrayCommaIsAnErrorAtTheComma) {
  const ModelRegistry registry = test_models::registry();
  const std::string stray = ": invalid YAML: unexpected ',' outside a flow collection";
  EXPECT_EQ(error_of_text(",", registry), "inline.yaml:1:1" + stray);
  EXPECT_EQ(error_of_text("- a\n,", registry), "inline.yaml:2:1" + stray);
  EXPECT_EQ(error_of_text("# one\n# two\n,\n", registry), "inline.yaml:3:1" + stray);
  EXPECT_EQ(error_of_text("study: s\nmodel: toy\n---\n,\n", registry), "inline.yaml:4:1" + stray);
  EXPECT_EQ(error_of_text("study: s\nmodel: toy\n,\n", registry),
            "inline.yaml:3:1: invalid YAML: end of map not found");
}

// Values echoed in a message are excerpts: at most 64 characters, control characters as '?'
// (a 1 MB name gave a 1 MB message). yaml-cpp itself refuses keys over 1024 characters.
TEST(MalformedStudy, EchoedValuesAreShortAndSanitized) {
  const ModelRegistry registry = test_models::registry();
  const std::string huge(1'000'000, 'x');
  EXPECT_EQ(error_of_text("study: '" + huge + " y'\nmodel: toy\n", registry),
            "inline.yaml:1:8: study: the study name has 1000002 characters, at most 200 fit the "
            "file names made from it (results, journal, Slurm shards)");
  const std::string name_error =
      error_of_text("study: '" + huge.substr(0, 150) + " y'\nmodel: toy\n", registry);
  EXPECT_EQ(name_error, "inline.yaml:1:8: study: '" + std::string(64, 'x') +
                            "...' is not a valid study name: use letters, digits, '_', '-' and "
                            "'.', starting with a letter or digit (it names the results file)");
  const std::string key_error =
      error_of_text("study: s\nmodel: toy\n" + huge.substr(0, 1000) + ": 1\n", registry);
  EXPECT_TRUE(key_error.starts_with("inline.yaml:3:1: " + std::string(64, 'x') +
                                    "...: unknown key (allowed: study"))
      << key_error;
  EXPECT_EQ(error_of_text("study: s\nmodel: \"a\\x1b[2Jb\"\n", registry).substr(0, 40),
            "inline.yaml:2:8: model: unknown model 'a");
  EXPECT_EQ(error_of_text("study: s\nmodel: \"a\\x1b[2Jb\"\n", registry).find('\x1b'),
            std::string::npos);
}

/// A folder of its own for the files of one test.
std::filesystem::path test_folder() {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("oddsweep_study_" + std::to_string(::getpid()) + "_" +
                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A study file or data file that is not a regular file (a device, a FIFO, a kernel
// pseudo-file) or is too large is refused before a byte is parsed: /dev/zero would never end.
TEST(MalformedStudy, OnlyRegularFilesOfBoundedSizeAreRead) {
  const ModelRegistry registry = test_models::registry();
  const auto dir = test_folder();
  const std::string fifo = (dir / "fifo.yaml").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string big = (dir / "big.yaml").string();
  std::ofstream(big) << "study: s\n";
  std::filesystem::resize_file(big, kMaxInputFileBytes + 1);  // sparse: no disk used
  const std::pair<std::string, std::string> cases[] = {
      {"/dev/zero", "it is not a regular file"},
      {fifo, "it is not a regular file"},
      {"/proc/self/environ", "it is not a regular file (a kernel pseudo-file)"},
      {big, "it is larger than the limit of 64 MiB"},
  };
  for (const auto& [path, why] : cases) {
    EXPECT_EQ(error_of(path, registry), path + ": cannot open the study file (" + why + ")");
    const std::string study = (dir / "data.yaml").string();
    std::ofstream(study) << "study: s\nmodel: toy\ncalibrate:\n  parameters: {kappa: [0.5, 2]}\n"
                            "  data: "
                         << path << "\n";
    EXPECT_EQ(error_of(study, registry),
              study + ":5:9: calibrate.data: cannot open the data file " + path + " (" + why +
                  "; a relative path starts at the study file's folder)");
  }
  std::filesystem::remove_all(dir);
}

// A data file that is not a table (here a password-file line, one field) is quoted as an
// excerpt only: 64 characters at most from any one field, 128 of the header.
TEST(MalformedStudy, DataFileErrorsQuoteOnlyAnExcerpt) {
  const ModelRegistry registry = test_models::registry();
  const auto dir = test_folder();
  const std::string secret =
      "root:$y$j9T$abcdefghijklmnopqrstuvwxyz0123456789ABCDEFGHIJKLMN:19000:0:99999:7:::";
  std::ofstream(dir / "shadow") << secret << "\n"
                                << "daemon:*:19000:0:99999:7:::\n";
  const std::string study = (dir / "s.yaml").string();
  std::ofstream(study) << "study: s\nmodel: toy\ncalibrate:\n  parameters: {kappa: [0.5, 2]}\n"
                          "  data: shadow\n";
  const std::string message = error_of(study, registry);
  EXPECT_EQ(message.find(secret), std::string::npos) << message;
  EXPECT_NE(message.find("'" + secret.substr(0, 64) + "...'"), std::string::npos) << message;
  std::filesystem::remove_all(dir);
}

TEST(MalformedStudy, FileThatCannotBeOpened) {
  const ModelRegistry registry = test_models::registry();
  EXPECT_EQ(error_of("/nonexistent/study.yaml", registry),
            "/nonexistent/study.yaml: cannot open the study file (No such file or directory)");
  EXPECT_EQ(error_of(kGoodDir, registry),
            kGoodDir + ": cannot open the study file (it is a directory)");
}

TEST(GoodStudy, MinimalStudyTakesTheModelsDefaults) {
  const ModelRegistry registry = test_models::registry();
  const std::string text = "study: minimal\nmodel: toy\n";
  const Study study = parse_study_text(text, "minimal.yaml", registry);
  const ModelInfo& toy = registry.find("toy");
  EXPECT_EQ(study.path, "minimal.yaml");
  EXPECT_EQ(study.text, text);
  EXPECT_EQ(study.text_sha256, sha256_hex(text));
  EXPECT_EQ(study.name, "minimal");
  EXPECT_EQ(study.model, "toy");
  EXPECT_EQ(study.description, "");
  EXPECT_TRUE(study.constants.empty());
  EXPECT_TRUE(study.parameters.empty());
  EXPECT_TRUE(study.axes.empty());
  EXPECT_EQ(study.combine, Combine::product);
  EXPECT_TRUE(study.derived.empty());
  EXPECT_EQ(study.integrator.method, toy.integrator.method);
  EXPECT_EQ(study.integrator.linear_solver, toy.integrator.linear_solver);
  EXPECT_EQ(study.integrator.rtol, 1e-7);
  EXPECT_EQ(study.integrator.atol, 1e-9);
  EXPECT_EQ(study.integrator.t_end, 20.0);
  EXPECT_EQ(study.integrator.max_steps, 5000);
  EXPECT_EQ(study.integrator.sample_dt, 0.05);
  EXPECT_EQ(study.integrator.record_dt, 0.1);
  EXPECT_EQ(study.observables, (std::vector<std::string>{"amplitude", "frequency"}));
  EXPECT_FALSE(study.record.has_value());
  EXPECT_FALSE(study.threshold.has_value());
  EXPECT_FALSE(study.calibration.has_value());
  EXPECT_EQ(study.output, "results/minimal.h5");
}

TEST(GoodStudy, EveryFeatureIsReadInFileOrder) {
  const ModelRegistry registry = test_models::registry();
  const std::string path = kGoodDir + "toy_every_feature.yaml";
  const Study study = parse_study(path, registry);
  EXPECT_EQ(study.path, path);
  EXPECT_EQ(study.text.substr(0, 30), "# Every feature of the study s");
  EXPECT_EQ(study.text_sha256, sha256_hex(study.text));
  EXPECT_EQ(study.name, "toy_every_feature");
  EXPECT_EQ(study.description,
            "A sweep of the drive ratio xi and the damping Gamma,\nwith the odd stiffness "
            "derived from them.\n");
  EXPECT_EQ(study.constants, (std::vector<std::pair<std::string, double>>{{"scale", 0.5}}));
  EXPECT_EQ(study.parameters,
            (std::vector<std::pair<std::string, double>>{{"kappa", 1.5}, {"N", 8.0}}));
  ASSERT_EQ(study.axes.size(), 2u);
  EXPECT_EQ(study.axes[0].name, "xi");
  EXPECT_EQ(study.axes[0].values, (std::vector<double>{0.0, 0.5, 1.0, 1.5, 2.0}));
  EXPECT_EQ(study.axes[1].name, "Gamma");
  EXPECT_EQ(study.axes[1].values, (std::vector<double>{0.3, 0.1, 0.2}));  // lists keep order
  EXPECT_EQ(study.combine, Combine::product);
  ASSERT_EQ(study.derived.size(), 1u);
  EXPECT_EQ(study.derived[0].name, "kappa_a");
  EXPECT_EQ(study.derived[0].expression, "scale * xi * Gamma * sqrt(kappa / I)");
  EXPECT_EQ(study.integrator.method, Method::cvode_adams);
  EXPECT_EQ(study.integrator.linear_solver, LinearSolver::dense);
  EXPECT_EQ(study.integrator.rtol, 1e-6);
  EXPECT_EQ(study.integrator.atol, 1e-9);  // not overridden: the model's
  EXPECT_EQ(study.integrator.t_end, 50.0);
  EXPECT_EQ(study.integrator.max_steps, 20000);
  EXPECT_EQ(study.integrator.sample_dt, 0.05);
  EXPECT_EQ(study.observables, (std::vector<std::string>{"frequency", "amplitude"}));
  ASSERT_TRUE(study.record.has_value());
  EXPECT_EQ(study.record->jobs, (std::vector<std::uint64_t>{14, 0}));  // 5 x 3 jobs: 0..14
  EXPECT_EQ(study.record->series, (std::vector<std::string>{"angles"}));
  ASSERT_TRUE(study.threshold.has_value());
  EXPECT_EQ(study.threshold->parameter, "xi");
  EXPECT_EQ(study.threshold->lower, 0.0);
  EXPECT_EQ(study.threshold->upper, 2.0);
  EXPECT_EQ(study.threshold->criterion, ThresholdCriterion::observable);
  EXPECT_EQ(study.threshold->observable, "amplitude");
  EXPECT_EQ(study.threshold->level, 0.1);
  EXPECT_EQ(study.threshold->xtol, 1e-8);
  EXPECT_EQ(study.threshold->scan_points, 11);
  EXPECT_EQ(study.threshold->max_evaluations, 50);
  ASSERT_TRUE(study.calibration.has_value());
  const CalibrationSpec& fit = *study.calibration;
  ASSERT_EQ(fit.parameters.size(), 2u);
  EXPECT_EQ(fit.parameters[0].name, "kappa");
  EXPECT_EQ(fit.parameters[0].lower, 1.0);
  EXPECT_EQ(fit.parameters[0].upper, 2.0);
  EXPECT_EQ(fit.parameters[0].start, 1.5);  // its fixed value
  EXPECT_EQ(fit.parameters[1].name, "scale");
  EXPECT_EQ(fit.parameters[1].start, 0.5);  // the constant's value
  ASSERT_EQ(fit.targets.size(), 3u);        // the inline target, then the data file's rows
  using Conditions = std::vector<std::pair<std::string, double>>;
  EXPECT_EQ(fit.targets[0].observable, "amplitude");
  EXPECT_EQ(fit.targets[0].value, 0.2);
  EXPECT_EQ(fit.targets[0].sigma, 0.05);
  EXPECT_EQ(fit.targets[0].at, (Conditions{{"xi", 1.0}, {"Gamma", 0.2}}));
  EXPECT_EQ(fit.targets[0].source, "study line 41, column 7");
  const std::string data = ODDSWEEP_SOURCE_DIR "/tests/data/calibration/every_feature_targets.csv";
  EXPECT_EQ(fit.targets[1].observable, "amplitude");
  EXPECT_EQ(fit.targets[1].value, 0.25);
  EXPECT_EQ(fit.targets[1].sigma, 0.01);
  EXPECT_EQ(fit.targets[1].at, (Conditions{{"xi", 0.5}, {"Gamma", 0.1}}));
  EXPECT_EQ(fit.targets[1].source,  // comments, blank lines and CRLF skipped
            "../calibration/every_feature_targets.csv:4");
  EXPECT_EQ(fit.targets[2].observable, "frequency");
  EXPECT_EQ(fit.targets[2].value, 0.75);
  EXPECT_EQ(fit.targets[2].at, (Conditions{{"xi", 1.5}, {"Gamma", 0.3}}));
  EXPECT_EQ(fit.targets[2].source, "../calibration/every_feature_targets.csv:6");
  EXPECT_EQ(fit.data, "../calibration/every_feature_targets.csv");
  std::ifstream bytes(data, std::ios::binary);
  EXPECT_EQ(fit.data_sha256, sha256_hex(std::string(std::istreambuf_iterator<char>(bytes), {})));
  EXPECT_EQ(fit.loss, CalibrationLoss::absolute);
  EXPECT_EQ(fit.algorithm, "LN_NELDERMEAD");
  EXPECT_EQ(fit.xtol_rel, 1e-6);
  EXPECT_EQ(fit.ftol_abs, 1e-12);
  EXPECT_EQ(fit.max_evaluations, 50);
  EXPECT_TRUE(fit.apply);
  EXPECT_EQ(study.output, "results/custom.h5");
}

TEST(GoodStudy, CalibrationDefaults) {
  const ModelRegistry registry = test_models::registry();
  const Study study = parse_study_text(
      "study: fit\nmodel: toy\ncalibrate:\n  parameters: {kappa: [0.5, 2]}\n"
      "  targets: [{observable: amplitude, value: 0.1}]\n",
      "fit.yaml", registry);
  ASSERT_TRUE(study.calibration.has_value());
  const CalibrationSpec& fit = *study.calibration;
  EXPECT_EQ(fit.parameters[0].start, 1.0);  // the model's default
  EXPECT_EQ(fit.targets[0].sigma, 1.0);
  EXPECT_TRUE(fit.targets[0].at.empty());
  EXPECT_EQ(fit.targets[0].source, "study line 5, column 13");
  EXPECT_EQ(fit.data, "");
  EXPECT_EQ(fit.loss, CalibrationLoss::least_squares);
  EXPECT_EQ(fit.algorithm, "LN_BOBYQA");
  EXPECT_EQ(fit.xtol_rel, 1e-8);
  EXPECT_EQ(fit.ftol_abs, 0.0);
  EXPECT_EQ(fit.max_evaluations, 200);
  EXPECT_FALSE(fit.apply);
}

TEST(GoodStudy, ThresholdDefaultsAndZip) {
  const ModelRegistry registry = test_models::registry();
  const Study study = parse_study_text(
      "study: zipped\nmodel: toy\nsweep:\n  kappa: [3, 1, 2]\n  I: {range: [1, 4, 1]}\n"
      "combine: zip\nthreshold:\n  parameter: kappa_a\n  bracket: [-0.5, 0.5]\n",
      "zipped.yaml", registry);
  EXPECT_EQ(study.combine, Combine::zip);
  EXPECT_EQ(study.axes[1].values, (std::vector<double>{1.0, 2.0, 3.0}));
  ASSERT_TRUE(study.threshold.has_value());
  EXPECT_EQ(study.threshold->criterion, ThresholdCriterion::growth_rate);
  EXPECT_EQ(study.threshold->observable, "");
  EXPECT_EQ(study.threshold->xtol, 1e-10);
  EXPECT_EQ(study.threshold->scan_points, 21);
  EXPECT_EQ(study.threshold->max_evaluations, 200);
}

TEST(GoodStudy, NumbersInEveryYamlSpelling) {
  const ModelRegistry registry = test_models::registry();
  const Study study = parse_study_text(
      "study: numbers\nmodel: toy\nsweep:\n  kappa: [+2, 3., 1e-3, !!float 7, 0.5E+1]\n",
      "numbers.yaml", registry);
  EXPECT_EQ(study.axes[0].values, (std::vector<double>{2.0, 3.0, 1e-3, 7.0, 5.0}));
}

TEST(Sha256, StandardVectors) {
  // FIPS 180-4 examples (NIST CSRC) and padding boundaries (55, 56, 64, 119, 120 bytes, where
  // the length field does or does not fit into the last block), checked with Python hashlib.
  const std::pair<std::string, const char*> vectors[] = {
      {"", "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"},
      {"abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"},
      {"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq",
       "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"},
      {std::string(55, 'a'), "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318"},
      {std::string(56, 'a'), "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a"},
      {std::string(64, 'a'), "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb"},
      {std::string(119, 'a'), "31eba51c313a5c08226adf18d4a359cfdfd8d2e816b13f4af952f7ea6584dcfb"},
      {std::string(120, 'a'), "2f3d335432c70b580af0e8e1b3674a7c020d683aa5f73aaaedfdc55af904c21c"},
      {std::string(1000000, 'a'),
       "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"},
  };
  for (const auto& [message, digest] : vectors) {
    EXPECT_EQ(sha256_hex(message), digest) << message.size() << " bytes";
    // In pieces of every size from 1 to 130 bytes (within a block, across one, several), and
    // read again after more bytes: the same digest.
    for (std::size_t piece = 1; piece <= 130 && message.size() < 200; ++piece) {
      Sha256 hash;
      for (std::size_t at = 0; at < message.size(); at += piece) {
        hash.update(std::string_view(message).substr(at, piece));
      }
      EXPECT_EQ(hash.hex(), digest) << message.size() << " bytes in pieces of " << piece;
    }
  }
  Sha256 growing;
  growing.update("ab");
  EXPECT_EQ(growing.hex(), sha256_hex("ab"));
  growing.update("c");
  EXPECT_EQ(growing.hex(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

// A long axis enters the identity by the hash of its values' text, hashed as it is made: the
// identity of a 100001-value axis is the one the whole text gave (computed with it).
TEST(Sha256, ALongAxisKeepsItsIdentity) {
  const ModelRegistry registry = test_models::registry();
  const Study study = parse_study_text(
      "study: s\nmodel: toy\nsweep:\n  kappa: {linspace: [1, 2, 100001]}\n", "s.yaml", registry);
  EXPECT_EQ(study.sha256, "551670a9406140c12456b01954dd08fe26f92d9a770e89ccf568157a545cbd25");
}

}  // namespace
}  // namespace oddsweep
