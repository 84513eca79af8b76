// The HDF5 results file. Layout (readable by h5py, and by xarray with engine="h5netcdf"):
//
//   /                     attrs: study, model, description, study_sha256, study_text,
//                                engine_version, git_commit, hdf5_version, sundials_version,
//                                combine, axes, observables (space-separated names),
//                                job_count; the integrator settings used (method,
//                                linear_solver, rtol, atol, t_end, max_steps, sample_dt,
//                                record_dt); one attribute per model parameter that is
//                                neither swept nor derived (its fixed or default value, units
//                                in <name>_units); derived:<name> = expression;
//                                constant:<name> = value, constant:<name>_units (the
//                                study's `units:`, "1" otherwise)
//   /<axis>               product sweeps: float64 coordinate per axis, an HDF5 dimension
//                         scale named exactly as the axis (attrs units, long_name: a short
//                         label of at most 40 characters, description: the model table's
//                         whole doc; a pseudo axis's units from the study's `units:`)
//   /job                  zip sweeps and studies without axes: int64 0..N-1, the one
//                         dimension scale; each axis is then a 1-D float64 dataset along it,
//                         named in the CF attribute `coordinates` of every per-job dataset
//   /<derived>            float64 per derived parameter, shaped by Plan::shape(): its value at
//                         each written job's point (NaN until the job runs, or where its point
//                         does not resolve), named in the CF attribute `coordinates` of
//                         every per-job dataset
//   /<observable>         float64 per study observable (study order), shaped by
//                         Plan::shape(), NaN fill; attrs units, long_name, description,
//                         _FillValue
//   /status               int32 per job, fill -1 (not_run); CF attrs flag_values,
//                         flag_meanings (status_table()); no _FillValue: not_run is a flag
//   /message              variable-length UTF-8 string per job ("" when ok)
//   /solver_steps         int64 per job (integrator steps, a failed job's too; 0 when not
//                         run), for cost maps
//   /rtol, /atol          float64 per job, /max_steps int64 per job: the settings the job
//                         ran with (the root's, or a --retry-failed's; 0 when not run)
//   /row_checksum         uint32 per job: CRC-32 of the job's row as stored (index, point,
//                         status, steps, settings, message, observables, recorded series; 0
//                         when not run), checked by every reader of rows (merge, --reuse,
//                         --retry-failed)
//   /threshold            group when requested (see write_threshold)
//   /orbit                group of a study with an `orbit:` block (see write_orbits)
//   /lyapunov             group of a study with a `lyapunov:` block (see write_lyapunov)
//   /calibration          group when the study calibrates (see write_calibration)
//   /series               attrs jobs, series; /series/job_<index>/: attrs job and every
//                         parameter the job ran with (model parameters, pseudo axes), `time`
//                         (s, a dimension scale) and one dataset per recorded series,
//                         (samples) or (samples, width) with a scale <series>_column: the
//                         columns' names (S1, S2) where the model names them, else 0..w-1
//   /refined              group of a study with a `refine:` block (write_refined): the refined
//                         jobs as one unstructured table along `refined_job`
//   /provenance           attrs host, user, started, finished, threads, command_line,
//                         study_text_sha256 (of the study file's text; study_sha256 at the
//                         root is the study's identity, engine/study/identity.hpp)
//
// A shard i of n (`run --shard i/n`) has the same root attributes, plus shard_index and
// shard_count, and holds only its own rows, the study's jobs i, i + n, i + 2n, ... (Shard):
//   /job                  int64, one per row, the job it holds (i + row n), the one dimension
//                         scale; checked by every reader of the shard's rows
//   /<axis>               float64 along `job`: each axis's value at the row's job, named in the
//                         CF attribute `coordinates` of every per-job dataset
//   /sample, /<input>, /sample_block, /sample_base  a sampling study's: int64 each row's
//                         sample point (its job mod the design's size), float64 its drawn
//                         inputs, and for a saltelli design int32 / int64 its matrix and
//                         base point, along `job`, named in the CF attribute `coordinates`
//                         (and the root's sample_* attributes, as a complete file's)
//   /<derived>, /<observable>, /status, /message, /solver_steps, /rtol, /atol, /max_steps,
//   /row_checksum         as above, one value per row, along `job`
//   /series/job_<index>   the recorded jobs among its own, by their index in the study
//   /refined, /calibration, /provenance  as above (no /threshold, /orbit, /sensitivity, and no
//                         `sample` dimension: the merge computes those over every job)
// Its per-job datasets are chunked by shard_chunk_elements (detail/hdf5_file.hpp): a chunk
// holds its rows of 2^17 of the study's jobs, at most 4096 rows, so that `merge`, which reads
// each shard's rows of one block of jobs at a time, decompresses every chunk about once.
//
// A virtual merge (`merge --virtual`, virtual_merge.cpp) has the complete file's layout, plus
// the root attribute virtual_shards (the shard count), its per-job datasets HDF5 virtual
// datasets that hold nothing: each maps the whole of /virtual/<name>, the dataset in job order
// (1-D, N jobs), which maps shard i's dataset <name> to the jobs i, i + n, ... The groups
// (threshold, orbit, sensitivity, refined, calibration, provenance) and the coordinates are
// real datasets, as in any file; its rows are refused by the readers of rows (RowReader).
//
// Every per-job dataset has the dimension scales attached, is chunked along the job order
// (up to 4096 jobs a chunk), shuffled and deflated: unwritten jobs cost no space. Things that
// change every run live only in /provenance, and no object records a modification time, so
// `h5diff --exclude-path /provenance a.h5 b.h5` finds two runs of a study identical. The file
// is written to OUT.h5.partial and renamed into place by commit() after an fsync: a reader
// never sees half a file; an uncommitted writer removes its partial file.
//
// HDF5 is not thread-safe in this build: one thread makes every call of a writer.
#pragma once

#include "job_result.hpp"
#include "registry.hpp"
#include "sample_statistics.hpp"
#include "study.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace oddsweep {

struct Study;
class Plan;
struct ThresholdResult;
struct OrbitTable;
struct LyapunovTable;
struct CalibrationResult;

/// Which share of a study's grid a process runs and a file holds: job i belongs to shard
/// i mod count, so shard `index` holds the jobs index, index + count, index + 2 count, ...
/// (its rows 0, 1, 2, ...). 0 of 1: the whole grid.
struct Shard {
  std::uint32_t index = 0;
  std::uint32_t count = 1;
  bool selects(std::uint64_t job) const { return job % count == index; }
  /// The shard's share of `jobs` jobs: its row count.
  std::uint64_t size(std::uint64_t jobs) const {
    return jobs / count + (index < jobs % count ? 1 : 0);
  }
  /// The job of the shard's row `row`.
  std::uint64_t job(std::uint64_t row) const { return index + row * count; }
  /// The shard's first row whose job is `job` or later: its rows of the jobs [a, b) are
  /// row_from(a) .. row_from(b) - 1.
  std::uint64_t row_from(std::uint64_t job) const {
    return job <= index ? 0 : (job - index + count - 1) / count;
  }
};

/// Things that change every run, kept apart from the results.
struct RunProvenance {
  std::string host;
  std::string user;
  std::string started;   ///< ISO 8601 UTC
  std::string finished;  ///< ISO 8601 UTC
  int threads = 1;
  int ranks = 1;  ///< MPI ranks
  std::string command_line;
  std::string study_text_sha256;  ///< SHA-256 of the study file's text as read
  /// How the rows came to be, when not by one plain run: resumed runs, retried jobs and the
  /// integrator settings they used, merged shards.
  std::string history;
};

/// The refined jobs of a study's `refine:` block (engine/study/refine.hpp), for /refined.
struct RefinedTable {
  std::vector<std::string> axes;            ///< the sweep's axes, file order
  std::vector<std::vector<double>> points;  ///< per refined job: its axis values
  std::vector<std::int32_t> levels;         ///< per refined job: its level, 1, 2, ...
  std::vector<JobResult> rows;              ///< per refined job, in job order
  std::int32_t level_count = 0;             ///< levels run
  bool ran = true;  ///< false: refinement did not run (a shard, a merge of shards)
  bool budget_reached = false;
  std::string stop_reason;  ///< why it ended, or why it did not run
};

/// One output's statistics over a sampling study's design (sample_statistics.hpp), for
/// /sensitivity: per point of `axes` (row-major), the statistics over the sample.
struct SensitivityOutput {
  std::string name;  ///< an observable of the study, or `threshold`
  std::string units, long_name;
  std::vector<Axis> axes;  ///< the grid's dimensions (empty: one point)
  std::vector<SummaryStatistics> summary;
  std::vector<SobolIndices> indices;  ///< saltelli designs only
};

/// The shard files of a virtual merge, in shard order (shard i of n at position i).
struct VirtualShards {
  std::vector<std::string> files;
};

/// The rows of the consecutive jobs first .. first + size - 1, held by columns: a merge's
/// block of the merged file. A slot holds 37 bytes of status, steps and settings and 8 bytes
/// an observable (a JobResult takes about 250 with its observables' allocation), so that a
/// memory budget holds about four times as many rows, and each shard is opened a quarter as
/// often. Messages and recorded series are kept only for the rows that have them.
struct RowBlock {
  std::uint64_t first = 0;
  std::size_t size = 0;
  std::size_t observable_count = 0;
  std::vector<std::int32_t> status;  ///< per slot; JobStatus::not_run where no row is placed
  std::vector<std::int64_t> solver_steps;
  std::vector<double> rtol, atol;
  std::vector<std::int64_t> max_steps;
  std::vector<double> observables;  ///< observable o of slot s at o * size + s
  std::vector<std::pair<std::size_t, std::string>> messages;  ///< (slot, message), not empty
  std::vector<JobResult> recorded;  ///< the whole rows of recorded jobs, with their series

  /// Bytes a slot takes here (status, steps, settings, observables) and in
  /// ResultWriter::write's columns while the block is written (its checksum, message pointer,
  /// job index and `derived` derived parameters).
  static std::size_t slot_bytes(std::size_t observables, std::size_t derived) {
    return 4 + 4 * 8 + 8 * observables + 4 + 8 + 8 + 8 * derived;
  }
  /// Empties the block for the jobs first .. first + size - 1.
  void reset(std::uint64_t first_job, std::size_t slots, std::size_t observables);
  /// Places `row` at its job's slot; false, and nothing changed, where the slot holds a row
  /// already. Throws StoreError for a job outside the block or another observable count.
  bool place(JobResult&& row);
  bool filled(std::size_t slot) const;
};

class ResultWriter {
 public:
  /// Creates `path`.partial with the full layout (every observable NaN, status not_run), or
  /// for a shard of several (`shard`.count > 1) the shard's layout: its own rows only, along
  /// `job` (see the layout above). Throws StoreError naming the file when it cannot be
  /// created.
  ResultWriter(const std::string& path, const Study& study, const ModelInfo& model,
               const Plan& plan, const Shard& shard = {});
  /// Creates `path`.partial as a virtual merge of `shards` (`merge --virtual`;
  /// virtual_merge.cpp): the complete file's layout, its per-job datasets HDF5 virtual
  /// datasets over the same-named datasets of the shards, which stay where they are (named
  /// relative to `path`'s folder), and the root attribute virtual_shards (their count).
  /// write() then checks each batch as ever and writes only the recorded series: the values
  /// are the shards'. The groups (threshold, orbit, sensitivity, refined, calibration) are
  /// written as in any file.
  ResultWriter(const std::string& path, const Study& study, const ModelInfo& model,
               const Plan& plan, const VirtualShards& shards);
  ~ResultWriter();  ///< removes the partial file if commit() was not reached
  ResultWriter(const ResultWriter&) = delete;
  ResultWriter& operator=(const ResultWriter&) = delete;

  /// Writes a batch of results (any indices, any order, a shard's own jobs only; a job
  /// written again is replaced):
  /// one write per dataset per batch, so memory is bounded by the batch; a batch of whole
  /// chunks of consecutive jobs (what `merge` writes) writes each of them once. A journal of
  /// JobResults replayed through write() rebuilds the same file. Throws StoreError for an index
  /// outside the plan, a wrong observable count, an index twice in one batch, or a series for a job
  /// not in record.jobs.
  void write(std::span<const JobResult> results);
  /// Writes a block of consecutive jobs of a complete file (not a shard), every slot holding
  /// a row, in one write per dataset: the same values as write() of the block's JobResults.
  /// Throws StoreError for a shard's writer, an empty slot, or a block outside the plan.
  void write(const RowBlock& block);
  /// The /threshold group: attrs parameter, criterion (observable, level), algorithm, note,
  /// bracket, xtol, scan_points, max_evaluations; datasets value, criterion, found (int8),
  /// bracket_lower, bracket_upper, evaluations, hopf (int8), frequency, period,
  /// crossing_speed, nlopt_result, message, roundoff_limited (int8) over the curve axes
  /// (dimension scales in the group named as the axes), or over `point` (length 1) without
  /// curve axes. value and criterion are NaN where not found; frequency, period and
  /// crossing_speed NaN for the observable criterion. Throws StoreError when written twice.
  void write_threshold(const ThresholdResult& threshold);
  /// The /orbit group (orbit_group.cpp): attrs transient, max_period, tolerance,
  /// max_iterations, rtol, atol, monodromy, stability_margin, trivial, symmetries, rolls,
  /// segments, seed; over the sweep's dimensions (the axes of a product sweep, else `job`):
  /// status, converged (int8), reason, source, iterations, residual, solver_steps, period,
  /// frequency, stability, largest_nontrivial, trivial_deviation, shift_<symmetry> and
  /// drift_<symmetry> per symmetry, observable_<name> per stored observable (on the orbit);
  /// over those and
  /// `multiplier`: multiplier_real, multiplier_imag, multiplier_trivial (int8). NaN where the
  /// job's orbit did not converge (none of these with `jobs: false`). With `continuation`,
  /// the subgroup /orbit/branch: attrs parameter, bounds, step, start_amplitude, max_points,
  /// grid, multipliers (every, none: then the multipliers NaN and stability ""); over `branch` (one
  /// per threshold curve point): the curve's axes, hopf_<parameter>, end (why it ends), points;
  /// over (branch, branch_point): <parameter>, period, stability, largest_nontrivial,
  /// trivial_deviation, shift_<symmetry>, observable_<name>; over (branch, branch_point,
  /// multiplier): multiplier_real, multiplier_imag, multiplier_trivial; over `bifurcation`:
  /// bifurcation_branch, bifurcation_kind (fold, period_doubling, torus), bifurcation_<parameter>,
  /// bifurcation_period, bifurcation_located, bifurcation_after. Throws StoreError when written
  /// twice.
  void write_orbits(const OrbitTable& table);
  /// The /lyapunov group (lyapunov_group.cpp): attrs transient, duration, renormalise,
  /// batches, confidence, project, rate, section, section_level, section_direction, rtol,
  /// atol; over the sweep's dimensions: ok (int8), reason, exponent (1/s), exponent_error,
  /// exponent_lower, exponent_upper, intervals, solver_steps, crossings, and with a rate
  /// rate_<symmetry>, rate_<symmetry>_error, _lower, _upper, rate_reason; over those and
  /// `batch`: batch_exponent (and batch_rate_<symmetry>); the return map of each job in
  /// /lyapunov/section/job_<i>: `time` of each crossing (its dimension), state (crossing,
  /// state_component) and with a rate drift_<symmetry>. Throws StoreError when written twice.
  void write_lyapunov(const LyapunovTable& table);
  /// The /calibration group. attrs algorithm, loss (least_squares or absolute), loss_at_fit,
  /// evaluations, nlopt_result, converged, bound_active, roundoff_limited, applied (int8: the
  /// sweep ran at the fitted values, which are then also the root attributes of those
  /// parameters and constants), message, xtol_rel, ftol_abs, max_evaluations, data and
  /// data_sha256 (the targets' data file). Subgroups, each with its index dimension scale:
  ///   parameters/  (parameter): name, units, value (the fit), start, lower, upper, at_bound
  ///                (int8: -1 lower, +1 upper, 0 inside)
  ///   targets/     (target): observable, source (where the target was given), value (the
  ///                value wanted), sigma, fitted (the observable at the fit), residual
  ///                ((fitted - target) / sigma); conditions/<symbol> (target): the value each
  ///                condition symbol took in each target's run
  ///   history/     (evaluation): loss, values (evaluation x parameter): every evaluation
  /// Throws StoreError when written twice.
  void write_calibration(const CalibrationResult& calibration);
  /// Copies the /calibration group of the results file (or shard) `source` as it is: the fit
  /// of a run whose rows this file is built from. Throws StoreError when written twice.
  void copy_calibration(const std::string& source);
  /// The /refined group: attrs observable, criterion, tolerance (jump), axes, depth,
  /// max_jobs, grid_jobs, levels, ran (int8: 0 in a shard or a merge of shards, which run
  /// the grid only), budget_reached (int8), stop_reason; along the dimension scale
  /// `refined_job` (0..N-1): job (int64, the job's index in the run, after the grid's), one
  /// float64 dataset per axis (the job's coordinates, attrs units, long_name, named in the CF
  /// attribute `coordinates` of the others), level (int32), one float64 per study
  /// observable (NaN fill, _FillValue), status, message, solver_steps, rtol, atol,
  /// max_steps and row_checksum as the grid's. Readable as xarray.open_dataset(path,
  /// group="refined", engine="h5netcdf"). Throws StoreError when written twice.
  void write_refined(const RefinedTable& table, const Study& study);
  /// Copies the /refined group of `source` as it is (a file whose rows this one is built
  /// from, searched again); nothing when it has none.
  void copy_refined(const std::string& source);
  /// The /sensitivity group of a sampling study (attrs method, design, size, seed, inputs,
  /// distributions, quantiles, bootstrap, confidence, estimators; one subgroup per output,
  /// readable as xarray.open_dataset(path, group="sensitivity/<output>", engine="h5netcdf"):
  /// over the output's axes (dimension scales named as the axes, or `point` of length 1),
  /// `input` (0..d-1, with the coordinate input_name) and `probability` (of the quantiles):
  /// count (int64: the values used), mean, mean_se, std, std_se, quantile, quantile_se, and
  /// for a saltelli design variance, S1, S1_low, S1_high, ST, ST_low, ST_high (over input).
  /// Throws StoreError when written twice.
  void write_sensitivity(const std::vector<SensitivityOutput>& outputs, const Study& study);
  /// The /provenance group (replaced when written again).
  void write_provenance(const RunProvenance& provenance);
  /// Closes, fsyncs and renames the partial file to `path`.
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What identifies a results file or a shard of one.
struct ResultsHeader {
  std::string study;
  std::string study_sha256;
  std::string study_text;
  std::uint64_t job_count = 0;
  std::uint32_t shard_index = 0;  ///< 0 of 1 for a complete (unsharded) file
  std::uint32_t shard_count = 1;
  std::string history;  ///< /provenance/history ("" when absent)
  /// A virtual merge's shard count (root attribute virtual_shards): its rows are in its
  /// shards, which no reader of rows reads through it. 0: the file holds its rows.
  std::uint32_t virtual_shards = 0;
};
/// Throws StoreError for a missing, non-HDF5 or non-oddsweep file, and for a shard index and
/// count that are not 0 <= index < count.
ResultsHeader read_results_header(const std::string& path);

/// Calls `on_row` for every job of the file that was run (status not not_run), in index
/// order, as the JobResult that produced it: the unit `oddsweep merge` and `--retry-failed`
/// move around. Recorded series come back in the model's concatenated layout; columns of
/// series the study did not record are NaN (the writer drops them again). Reads one chunk of
/// jobs at a time. `study` must be the file's own study (check the SHA-256 first). Trusts
/// nothing the file says: throws StoreError ("the file is damaged") for a job count that is
/// not the study's, a per-job dataset of another size, a status code no oddsweep writes, a
/// series dataset not shaped as its series, or a row that does not match its row_checksum.
void read_results(const std::string& path, const Study& study, const ModelInfo& model,
                  const std::function<void(JobResult&&)>& on_row);
/// The same for the jobs begin..end-1 only, checked alike: what `merge` reads of each shard
/// for one block of the merged file. Throws StoreError also for a range outside the sweep.
void read_results(const std::string& path, const Study& study, const ModelInfo& model,
                  std::uint64_t begin, std::uint64_t end,
                  const std::function<void(JobResult&&)>& on_row);

/// One results file or shard open for reading its rows by ranges of jobs, checked as
/// read_results checks them: what `merge` keeps of each shard between its blocks, so that a
/// shard is opened and its datasets' storage checked once, not once a block (two thirds of a
/// merge of 256 shards' time, measured). While it lives, it is a watched read (ReadWatch).
/// Throws StoreError as read_results does.
class RowReader {
 public:
  RowReader(const std::string& path, const Study& study, const ModelInfo& model);
  ~RowReader();
  RowReader(const RowReader&) = delete;
  RowReader& operator=(const RowReader&) = delete;
  /// Calls `on_row` for every run job of begin..end-1, in index order.
  void read(std::uint64_t begin, std::uint64_t end,
            const std::function<void(JobResult&&)>& on_row) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The same for the rows of the file's /refined group (nothing when it has none), each with
/// its job's axis values, checked alike (indices after the grid's, one point per row).
void read_refined_results(const std::string& path, const Study& study, const ModelInfo& model,
                          const std::function<void(JobResult&&, std::vector<double>&&)>& on_row);

/// Where the chunk of the per-job datasets that holds `job` ends, in job order (one past its
/// last job): a block of jobs from one chunk's start to another's end is written as whole
/// chunks, each once, and no other block touches them.
std::uint64_t chunk_end(const Plan& plan, std::uint64_t job);

/// The fit stored in a file's /calibration group: what `merge` and `search` compare between
/// files before copying the group.
struct StoredCalibration {
  std::vector<std::string> names;  ///< the fitted symbols, in the group's order
  std::vector<double> values;      ///< the fit
  double loss = 0;                 ///< the loss at the fit
  bool usable = false;             ///< converged and on no bound
};
/// nullopt when the file has no /calibration group. Throws StoreError.
std::optional<StoredCalibration> read_stored_calibration(const std::string& path);

/// The failed jobs (job index -> its message), each kind of failure with its count and first
/// job, first jobs in order: "27 failed job(s), 1 kind(s) of failure:\n  27 x (first: job 3):
/// MESSAGE\n". Messages that differ only in their numbers (the time a solver stopped at) are
/// one kind, shown by its first job's message (cut at 300 characters); ten kinds at most, then
/// how many more. "" when none failed. What `run` prints after writing the rows, and `info`
/// for the file's failed jobs.
std::string failure_report(const std::unordered_map<std::uint64_t, std::string>& failed);

/// Human-readable summary of a results file for `oddsweep info`: study, model, axes,
/// observables, status counts, the failures by kind (failure_report of the grid's and the
/// refined jobs), threshold. Throws StoreError.
std::string summarize_results(const std::string& path);
/// The same as one JSON object (`oddsweep info --json`; its schema: docs/json.md).
std::string summarize_results_json(const std::string& path);

/// Version strings of the linked libraries, e.g. "1.10.8".
std::string hdf5_version();

/// The CPU time HDF5 may spend in one call of a read before the read ends the process with
/// the I/O exit code (HDF5 1.10.8 loops for ever on some damaged files: ReadWatch in
/// detail/hdf5_file.hpp): `ODDSWEEP_HDF5_STALL_SECONDS` (README.md), read once, else
/// kDefaultHdf5StallCpuSeconds. Throws StudyError, naming the variable, for a value that is
/// not a positive number of seconds.
inline constexpr double kDefaultHdf5StallCpuSeconds = 10.0;
double hdf5_stall_cpu_seconds();

/// HDF5 objects (files, groups, datasets, types, attributes) this process holds open: 0
/// whenever no reader or writer is alive, whatever a read failed on. The fuzz harnesses and
/// their regression test check it after every input, since a leaked handle is never a leak
/// LeakSanitizer sees (HDF5 frees its identifiers at exit).
long open_hdf5_objects();

}  // namespace oddsweep
