#include "distribute.hpp"

#include "error.hpp"
#include "journal.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>

#ifdef ODDSWEEP_WITH_MPI
#include <mpi.h>
#endif

namespace oddsweep {

#ifndef ODDSWEEP_WITH_MPI

MpiSession::MpiSession() = default;
MpiSession::~MpiSession() = default;
void MpiSession::abort_all(int exit_code) const { std::exit(exit_code); }

SweepSummary run_distributed_sweep(const Study& study, const ModelInfo& model, const Plan& plan,
                                   const ResultSink& sink, const SweepOptions& options,
                                   const MpiSession&) {
  return run_sweep(study, model, plan, sink, options);
}

std::vector<std::vector<double>> share_points(std::vector<std::vector<double>> points, std::size_t,
                                              const MpiSession&) {
  return points;
}

#else

namespace {

// A stop request on any rank (a signal that reached only some of them) stops every rank: a
// worker that has one says so with its rows, rank 0 then hands out no more work and answers
// each worker's next request with kTagStop, and every rank ends as interrupted.
constexpr int kTagRequest = 1;   // worker -> 0: the rows of its last block (maybe none)
constexpr int kTagWork = 2;      // 0 -> worker: job indices (none: every job is handed out)
constexpr int kTagStopping = 3;  // worker -> 0: as kTagRequest, and this rank has a stop request
constexpr int kTagStop = 4;      // 0 -> worker: a stop request, no more work

bool under_mpi_launcher() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"}) {
    if (std::getenv(var)) return true;
  }
  return false;
}

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw IntegrationError(std::string("MPI: ") + what + " failed");
}

SweepSummary coordinate(const Plan& plan, const ResultSink& sink, const SweepOptions& options,
                        int workers) {
  SweepSummary summary;
  const auto start = std::chrono::steady_clock::now();
  // Small blocks balance the load; a worker asks again as soon as it is done.
  JobBlocks blocks(plan.job_count(),
                   options.block_size
                       ? options.block_size
                       : 8 * static_cast<std::uint64_t>(std::max(1, options.threads)),
                   options.selected);
  const std::uint64_t to_run = options.selected ? options.selected_count : plan.job_count();
  std::vector<char> buffer;
  std::vector<JobResult> rows;
  int active = workers;
  while (active > 0) {
    MPI_Status status;
    check(MPI_Probe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &status), "MPI_Probe");
    int bytes = 0;
    MPI_Get_count(&status, MPI_BYTE, &bytes);
    buffer.resize(static_cast<std::size_t>(bytes));
    check(MPI_Recv(buffer.data(), bytes, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG,
                   MPI_COMM_WORLD, MPI_STATUS_IGNORE),
          "MPI_Recv");
    if (status.MPI_TAG == kTagStopping) request_stop(std::chrono::milliseconds(0));
    rows.clear();
    for (std::size_t used = 0; used < buffer.size();) {
      JobResult r;
      const std::size_t n = decode_result(buffer.data() + used, buffer.size() - used, r);
      if (n == 0) throw IntegrationError("MPI: a worker sent a malformed result row");
      used += n;
      rows.push_back(std::move(r));
    }
    if (!rows.empty()) {
      const auto s0 = std::chrono::steady_clock::now();
      sink(rows);
      summary.sink_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
      for (const auto& r : rows) (r.status == JobStatus::ok ? summary.ok : summary.failed)++;
      summary.jobs += rows.size();
    }
    const bool stop = stop_requested();
    const std::vector<std::uint64_t> jobs = stop ? std::vector<std::uint64_t>{} : blocks.next();
    check(MPI_Send(jobs.data(), static_cast<int>(jobs.size()), MPI_UINT64_T, status.MPI_SOURCE,
                   stop ? kTagStop : kTagWork, MPI_COMM_WORLD),
          "MPI_Send");
    if (jobs.empty()) --active;
  }
  summary.interrupted = stop_requested() && summary.jobs < to_run;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

void work(const Study& study, const ModelInfo& model, const Plan& plan,
          const SweepOptions& options) {
  JobRunner runner(study, model, plan, options.threads, false, 0);
  std::vector<char> rows;
  std::vector<std::uint64_t> jobs;
  for (;;) {
    check(MPI_Send(rows.data(), static_cast<int>(rows.size()), MPI_BYTE, 0,
                   stop_requested() ? kTagStopping : kTagRequest, MPI_COMM_WORLD),
          "MPI_Send");
    MPI_Status status;
    check(MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &status), "MPI_Probe");
    int count = 0;
    MPI_Get_count(&status, MPI_UINT64_T, &count);
    jobs.resize(static_cast<std::size_t>(count));
    check(MPI_Recv(jobs.data(), count, MPI_UINT64_T, 0, status.MPI_TAG, MPI_COMM_WORLD,
                   MPI_STATUS_IGNORE),
          "MPI_Recv");
    if (status.MPI_TAG == kTagStop) request_stop(std::chrono::milliseconds(0));
    if (jobs.empty()) break;
    rows.clear();
    runner.run(jobs, [&](std::span<const JobResult> done) {
      for (const auto& r : done) encode_result(r, rows);
    });
  }
  const SolverStats s = runner.totals();
  long mine[7] = {s.steps,           s.rhs_evaluations,     s.jacobian_evaluations,
                  s.linear_setups,   s.error_test_failures, s.nonlinear_failures,
                  s.root_evaluations};
  MPI_Reduce(mine, nullptr, 7, MPI_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
  MPI_Reduce(&s.linear_solver_seconds, nullptr, 1, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
}

}  // namespace

MpiSession::MpiSession() {
  if (!under_mpi_launcher()) return;
  int provided = 0;
  // Only the main thread calls MPI; OpenMP threads compute.
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
    throw IntegrationError("MPI_Init_thread failed");
  }
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  if (initialised_) MPI_Finalize();
}

void MpiSession::abort_all(int exit_code) const {
  if (initialised_) MPI_Abort(MPI_COMM_WORLD, exit_code);
  std::exit(exit_code);
}

std::vector<std::vector<double>> share_points(std::vector<std::vector<double>> points,
                                              std::size_t axes, const MpiSession& mpi) {
  if (mpi.size() == 1) return points;
  std::vector<double> flat;
  std::uint64_t count = points.size();
  check(MPI_Bcast(&count, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "MPI_Bcast");
  if (mpi.rank() == 0) {
    for (const auto& point : points) flat.insert(flat.end(), point.begin(), point.end());
  } else {
    flat.resize(count * axes);
  }
  if (count > 0) {
    check(MPI_Bcast(flat.data(), static_cast<int>(flat.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD),
          "MPI_Bcast");
  }
  if (mpi.rank() == 0) return points;
  points.assign(count, std::vector<double>(axes));
  for (std::uint64_t k = 0; k < count; ++k) {
    std::copy_n(flat.begin() + static_cast<std::ptrdiff_t>(k * axes), axes, points[k].begin());
  }
  return points;
}

SweepSummary run_distributed_sweep(const Study& study, const ModelInfo& model, const Plan& plan,
                                   const ResultSink& sink, const SweepOptions& options,
                                   const MpiSession& mpi) {
  if (mpi.size() == 1) return run_sweep(study, model, plan, sink, options);
  if (mpi.rank() != 0) {
    work(study, model, plan, options);
    return {};
  }
  SweepSummary summary = coordinate(plan, sink, options, mpi.size() - 1);
  long zero[7] = {0, 0, 0, 0, 0, 0, 0};
  long total[7] = {0, 0, 0, 0, 0, 0, 0};
  MPI_Reduce(zero, total, 7, MPI_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
  const double no_linear_solver_time = 0.0;
  double linear_solver_seconds = 0.0;
  MPI_Reduce(&no_linear_solver_time, &linear_solver_seconds, 1, MPI_DOUBLE, MPI_SUM, 0,
             MPI_COMM_WORLD);
  summary.totals = {total[0], total[1], total[2], total[3],
                    total[4], total[5], total[6], linear_solver_seconds};
  return summary;
}

#endif

}  // namespace oddsweep
