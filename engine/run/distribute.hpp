// Sharing a sweep among MPI ranks (`mpirun -n R oddsweep run STUDY`).
//
// Rank 0 is the coordinator and the only writer: it hands out small blocks of job indices on
// request (dynamic load balancing: near a bifurcation jobs differ in cost by orders of
// magnitude), receives the finished rows and passes them to the same sink as a single-process
// run (journal, then HDF5). Ranks 1..R-1 compute with their own OpenMP threads. A row depends
// only on its job, so the results file is identical to a single-process run.
//
// Stopping: a stop request on any rank (mpirun sends SIGTERM to every rank on SIGTERM or
// SIGINT) stops them all: rank 0 hands out no more work, journals the rows the workers still
// send (their running jobs get the grace time), tells each worker to stop, and every rank
// ends as interrupted (exit 5).
//
// Built when Open MPI is found (CMake option ODDSWEEP_MPI, on by default); MPI is initialised
// only when the process was started by an MPI launcher, so a plain `oddsweep run` never pays
// for it.
#pragma once

#include "schedule.hpp"

#include <cstddef>
#include <vector>

namespace oddsweep {

/// RAII for MPI_Init_thread/MPI_Finalize. Without MPI (or not under a launcher): one rank.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Ends every rank (an error on rank 0 would otherwise leave the workers waiting).
  [[noreturn]] void abort_all(int exit_code) const;

 private:
  bool initialised_ = false;
  int rank_ = 0;
  int size_ = 1;
};

/// Rank 0 hands every rank the points of a refinement level (engine/study/refine.hpp), which
/// only it can compute (it alone has the rows): on rank 0 `points` is sent and returned, on the
/// other ranks it is ignored and rank 0's is returned. Every rank calls it once a level, and
/// once more with none at the end. With one rank it returns `points`.
std::vector<std::vector<double>> share_points(std::vector<std::vector<double>> points,
                                              std::size_t axes, const MpiSession& mpi);

/// Rank 0: coordinates the workers and feeds `sink`; other ranks: compute what rank 0 hands
/// out (their `sink` and `options.selected` are unused). With one rank this is run_sweep.
SweepSummary run_distributed_sweep(const Study& study, const ModelInfo& model, const Plan& plan,
                                   const ResultSink& sink, const SweepOptions& options,
                                   const MpiSession& mpi);

}  // namespace oddsweep
