// A study file, parsed and validated into typed values. Schema: configs/README.md.
//
// parse_study() is strict: any problem (unknown key, wrong type, empty or reversed range,
// unknown parameter, a swept parameter also fixed, a derived expression that does not parse
// or names an unknown symbol, a non-finite number) raises StudyError with the message
//     FILE:LINE:COLUMN: key.path: what is wrong (what to do)
// before any job runs; nothing is written for an invalid study.
#pragma once

#include "model.hpp"
#include "registry.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace oddsweep {

// ---- limits (configs/README.md, "Limits"): what a run can hold, refused before any work ----

/// Jobs of a sweep's grid. A run holds a done flag per job and, when it refines, the refined
/// observable's value (8 bytes a job: 8 GB at the limit); the results file at least 30 bytes a
/// job and observable. At a millisecond a job, 10^9 jobs are 12 CPU-days.
constexpr std::uint64_t kMaxGridJobs = 1'000'000'000;
/// Refined jobs (refine.max_jobs): their points and values are held in memory, about 100
/// bytes a point.
constexpr std::uint64_t kMaxRefinedJobs = 10'000'000;
/// Samples of one job, t_end / sample_dt + 1: the run loop stops at each and observers keep
/// them. (The studies of configs/ take at most 6000.)
constexpr double kMaxSamplesPerJob = 1e7;
/// Numbers a recorded job holds, rows (t_end / record_dt + 1) times the model's series
/// columns and the time: 800 MB, which a journal row (at most 1 GiB) can hold.
constexpr double kMaxRecordedNumbersPerJob = 1e8;

/// A derived expression is echoed in a message whole up to this length; a longer one as the
/// stretch around the place at fault, so that the reason after it is never cut.
constexpr std::size_t kMaxQuotedExpression = 200;

/// One sweep axis: a parameter and the values it takes, in file order.
struct Axis {
  std::string name;
  std::vector<double> values;
};

/// A parameter computed from others by a muparser expression, e.g.
/// kappa_a = "xi * Gamma * sqrt(kappa / I)". Symbols: every model parameter, every axis, every
/// earlier derived parameter, and pseudo-parameters introduced by axes or `constants`.
struct DerivedParameter {
  std::string name;
  std::string expression;
};

enum class Combine { product, zip };

/// Which jobs record time series, and which series.
struct RecordSpec {
  std::vector<std::uint64_t> jobs;  ///< job indices whose series are stored
  std::vector<std::string> series;  ///< names from the model's series table (empty: all)
};

enum class ThresholdCriterion { growth_rate, observable };

/// `threshold:` block: where the criterion crosses zero along one parameter.
struct ThresholdSpec {
  std::string parameter;        ///< searched parameter (model parameter or axis name)
  double lower = 0, upper = 0;  ///< bracket
  ThresholdCriterion criterion = ThresholdCriterion::growth_rate;
  std::string observable;  ///< for the observable criterion
  double level = 0;        ///< for the observable criterion: crossing level
  double xtol = 1e-10;     ///< absolute tolerance on the parameter
  int scan_points = 21;    ///< coarse parallel scan before refinement
  int max_evaluations = 200;
};

enum class RefineCriterion {
  class_change,  ///< the corners' values are not all equal (a class observable: regime, ...)
  sign,          ///< the corners' values differ in sign (a zero crossing: a growth rate)
  jump,          ///< the corners' values span more than `tolerance`
};

/// The criterion as a study writes it: class, sign, jump.
inline const char* refine_criterion_name(RefineCriterion c) {
  return c == RefineCriterion::jump ? "jump" : c == RefineCriterion::sign ? "sign" : "class";
}

/// `refine:` block: after the grid of a product sweep, levels of bisection of the cells
/// whose corners differ in `observable` (engine/study/refine.hpp says how).
struct RefineSpec {
  std::string observable;  ///< a stored observable of the study
  RefineCriterion criterion = RefineCriterion::class_change;
  double tolerance = 0;            ///< for jump: in the observable's units, > 0
  std::vector<std::string> axes;   ///< the refined axes (default: every axis), file order
  int depth = 1;                   ///< levels of bisection, 1 to 30
  std::uint64_t max_jobs = 10000;  ///< refined jobs in all (the grid's not counted)
};

/// A symbol fitted by a calibration: a model parameter that is neither swept, derived nor an
/// integer, or a constant.
struct CalibrationParameter {
  std::string name;
  double lower = 0, upper = 0;  ///< bounds of the fit, inclusive, lower < upper
  double start = 0;             ///< first trial value (default: the symbol's value in the study)
};

/// One target of a calibration: `observable` should equal `value` in the run at the study's
/// parameters with the symbols of `at` set (every swept axis among them).
struct CalibrationTarget {
  std::string observable;  ///< a model observable
  double value = 0;
  double sigma = 1;  ///< scale of the residual (observable - value) / sigma, > 0
  std::vector<std::pair<std::string, double>> at;  ///< symbol values of this target's run
  /// Where it was given, independent of where the study is read from (a merge reads it from
  /// a shard file): "study line 12, column 5", or the data file as written and its line,
  /// "targets.csv:4".
  std::string source;
};

enum class CalibrationLoss {
  least_squares,  ///< sum of squared residuals (default)
  absolute,       ///< sum of absolute residuals (robust to outliers; not smooth at a zero)
};

/// `calibrate:` block: fit parameters so that the model's observables meet targets, before the
/// sweep (engine/search/calibrate.hpp).
struct CalibrationSpec {
  std::vector<CalibrationParameter> parameters;  ///< file order
  std::vector<CalibrationTarget> targets;        ///< inline targets, then the data file's rows
  std::string data;         ///< the data file as written in the study ("" when none)
  std::string data_sha256;  ///< of the data file's bytes (results provenance)
  CalibrationLoss loss = CalibrationLoss::least_squares;
  std::string algorithm = "LN_BOBYQA";  ///< NLopt algorithm name without NLOPT_
  double xtol_rel = 1e-8;               ///< relative tolerance on every fitted value
  double ftol_abs = 0;                  ///< absolute tolerance on the loss (0: not used)
  int max_evaluations = 200;            ///< loss evaluations (each runs every target once)
  bool apply = false;                   ///< run the sweep at the fitted values
};

enum class SampleMethod { random, lhs, sobol, halton };
enum class DistributionKind { uniform, normal, truncated_normal, lognormal };
enum class SampleDesignKind {
  plain,     ///< `size` draws of the inputs
  saltelli,  ///< `size` base points, each with its d + 2 runs A, B, AB_1..AB_d (Sobol' indices)
};

/// The law of one uncertain input (engine/study/sample.hpp draws it).
struct Distribution {
  DistributionKind kind = DistributionKind::uniform;
  /// uniform: lower, upper; normal: mean, standard deviation; truncated_normal: mean,
  /// standard deviation, lower, upper; lognormal: mu, sigma of ln x.
  std::vector<double> parameters;
};

/// One input of a `sample:` block: a model parameter or a pseudo-parameter of the derived
/// expressions, drawn per sample point.
struct UncertainInput {
  std::string name;
  Distribution distribution;
};

/// `sample:` block: a design of draws of uncertain inputs, crossed with the sweep's grid
/// (engine/study/sample.hpp).
struct SampleSpec {
  std::vector<UncertainInput> inputs;  ///< file order
  SampleMethod method = SampleMethod::sobol;
  SampleDesignKind design = SampleDesignKind::plain;
  std::uint64_t size = 0;  ///< draws (plain) or base points (saltelli)
  std::uint64_t seed = 0;
  std::vector<double> quantiles = {0.05, 0.5, 0.95};  ///< probabilities, ascending, in (0, 1)
  int bootstrap = 1000;                               ///< resamples of the intervals
  double confidence = 0.95;                           ///< of the bootstrap intervals
};

/// `orbit.continuation`: a branch of cycles followed in one parameter by pseudo-arclength
/// continuation from the Hopf point the threshold search locates (engine/orbit/branch.hpp).
struct BranchSpec {
  std::string parameter;        ///< the threshold's parameter (a model parameter or axis)
  double lower = 0, upper = 0;  ///< the branch ends where the parameter leaves [lower, upper]
  double step = 0;              ///< arclength step, in the units of the parameter, > 0
  double start_amplitude = 0;   ///< first point's radius |z| of the Hopf cycle, > 0
  int max_points = 200;         ///< points of the branch, the Hopf point's seed included
  /// The branch's start: 0, the threshold's Hopf point; otherwise it starts from each grid
  /// job's converged orbit and takes its second cycle at the job's value + start_step
  double start_step = 0;
  /// > 0: the branch also has a point at every lower + k grid it passes (k integer), corrected
  /// at that parameter, so that its values there need no interpolation; 0: none
  double grid = 0;
  /// The Floquet multipliers at every branch point (`multipliers: every`, the default), or at
  /// none (`none`: no monodromy formed, stability not computed, neither period doubling nor
  /// torus detected; folds are, by the parameter turning back)
  bool multipliers = true;
};

/// `orbit:` block: at every job, the periodic (or relative periodic) orbit by shooting from a
/// transient's seed, its Floquet multipliers and the observables on it (engine/orbit).
struct OrbitSpec {
  double transient = 0;   ///< s from the model's initial state to the seed, >= 0
  double max_period = 0;  ///< s: the seed's return to its section is looked for within it, > 0
  std::vector<std::string> symmetries;  ///< names from the model's symmetry table, file order
  int trivial = 0;                      ///< trivial multipliers (0: 1 + the model's zero modes)
  double tolerance = 1e-9;              ///< Newton: max |x(T) - g x(0)| relative to 1 + |x|
  int max_iterations = 40;
  double rtol = 1e-10, atol = 1e-12;  ///< the shooting's integrations
  bool finite_differences = false;    ///< `monodromy: differences` (default: sensitivities)
  double stability_margin = 1e-6;     ///< from the unit circle, of a critical multiplier
  bool jobs = true;  ///< an orbit at every grid job (`jobs: false`: the branch only)
  std::optional<BranchSpec> continuation;
  /// k: the orbit closes on the model's discrete symmetry G^k as well (0: not at all; a
  /// wheel's k faces rolled per period, < 0 the other way)
  int rolls = 0;
  int segments = 1;        ///< shooting segments per period (1: single shooting)
  bool hopf_seed = false;  ///< `seed: hopf`: from the rest state's Hopf mode (default transient)
};

/// Where `lyapunov.section` cuts the flow for the return map: the hyperplane through the
/// state after the transient normal to the flow there (`series` empty), or a level of one
/// column of the model's series (`series`, `column`: its offset in the concatenated row).
struct SectionSpec {
  std::string series;      ///< the model's series, or empty: the hyperplane
  std::size_t column = 0;  ///< offset of the column in the model's series row
  std::string column_name;
  double level = 0;
  int direction = +1;  ///< +1: crossings where the value rises, -1: where it falls
};

/// `lyapunov:` block: at every job, the largest Lyapunov exponent of the model's flow by
/// Benettin's method with batch-means errors, the return map of a section and the drift rate
/// along a symmetry (engine/orbit/lyapunov.hpp).
struct LyapunovSpec {
  double transient = 0;    ///< s before the average, >= 0
  double duration = 0;     ///< s averaged over, a whole number of batches of intervals
  double renormalise = 0;  ///< s between renormalisations of the tangent vector, > 0
  int batches = 10;        ///< of the batch means, >= 2
  double confidence = 0.95;
  /// Directions projected out of the tangent at each renormalisation: "time" (the flow's own
  /// direction) and names from the model's symmetry table, file order.
  std::vector<std::string> project;
  std::string rate;  ///< a translation of the symmetry table whose drift rate is measured
  SectionSpec section;
  double rtol = 0, atol = 0;  ///< the integration's (default: the study's integrator)
};

/// A study as the engine runs it. Every name in it has been checked against the model.
struct Study {
  std::string path;         ///< file it came from (for messages)
  std::string text;         ///< the file verbatim (stored in results)
  std::string sha256;       ///< the study's identity (engine/study/identity.hpp), hex
  std::string text_sha256;  ///< of `text`, hex (provenance)
  std::string name;         ///< `study:`
  std::string model;        ///< `model:` (registered name)
  std::string description;
  /// Pseudo-parameters: named values usable in derived expressions and as axes but not
  /// passed to the model (e.g. the drive ratio xi), from `constants:`.
  std::vector<std::pair<std::string, double>> constants;
  /// `units:` of constants and pseudo axes (a model parameter's unit is the model's), file
  /// order; one not named is dimensionless ("1").
  std::vector<std::pair<std::string, std::string>> units;
  std::vector<std::pair<std::string, double>> parameters;  ///< fixed values, file order
  std::vector<Axis> axes;                                  ///< file order
  Combine combine = Combine::product;
  std::vector<DerivedParameter> derived;  ///< evaluation order
  IntegratorSettings integrator;          ///< model defaults overridden by the study
  std::vector<std::string> observables;   ///< stored observables (default: all of the model)
  std::optional<RecordSpec> record;
  std::optional<ThresholdSpec> threshold;
  std::optional<CalibrationSpec> calibration;  ///< `calibrate:`
  std::optional<RefineSpec> refine;            ///< `refine:`
  std::optional<SampleSpec> sample;            ///< `sample:`
  std::optional<OrbitSpec> orbit;              ///< `orbit:`
  std::optional<LyapunovSpec> lyapunov;        ///< `lyapunov:`
  std::string output;                          ///< default results path, relative to the cwd, never
                                               ///< absolute nor leaving it
};

/// Whether job `index` of `study` records its time series (`record.jobs`).
inline bool records_series(const Study& study, std::uint64_t index) {
  if (!study.record) return false;
  const auto& jobs = study.record->jobs;
  return std::find(jobs.begin(), jobs.end(), index) != jobs.end();
}

/// NLopt algorithm names a calibration may ask for, without the NLOPT_ prefix (the schema of
/// `calibrate.algorithm`; calibration_block.cpp says why these).
const std::vector<std::string>& calibration_algorithms();

/// Reads and validates a study file against the registry. Throws StudyError.
Study parse_study(const std::string& path, const ModelRegistry& registry);
/// Same, from text (path used in messages only).
Study parse_study_text(const std::string& text, const std::string& path,
                       const ModelRegistry& registry);

/// The value `name` (a constant or a model parameter) has in the study before any job: the
/// constant's value, the fixed value, or the model's default. Throws ModelError for another
/// name.
double study_value(const Study& study, const ModelInfo& model, const std::string& name);

/// Why `path` cannot name a results file (a name the file system refuses once the journal's
/// suffix is added, a control character), or empty.
std::string output_path_problem(const std::string& path);

/// Lower-case hex SHA-256 of a byte string (FIPS 180-4).
std::string sha256_hex(const std::string& bytes);

/// The same over bytes given in pieces: the hash of a text never built whole.
class Sha256 {
 public:
  Sha256();
  void update(std::string_view bytes);
  /// The hash of everything given so far (more may follow).
  std::string hex();

 private:
  std::array<std::uint32_t, 8> hash_;
  std::array<unsigned char, 64> block_{};  ///< a block not yet full
  std::size_t filled_ = 0;
  std::uint64_t length_ = 0;
};

}  // namespace oddsweep
