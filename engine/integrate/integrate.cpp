// Integrators over SUNDIALS 6.4: CVODE (BDF + Newton with a dense or KLU-sparse direct
// solver, or Adams + fixed point), ARKODE ERKStep (Dormand-Prince 5(4)) and ARKStep with a
// diagonally implicit table (arkode_dirk: ARK4(3)6L[2]SA, Newton with the same linear solvers
// as BDF); and Boost.Odeint's Dormand-Prince 5(4) on a fixed-size state for small non-stiff
// models (odeint_stepper.hpp).
//
// Which method `auto` takes (resolve_method): BDF for a stiff model (ModelInfo::stiff: stiff
// bonds and contacts, where an explicit method's step is set by the fastest mode); for a
// non-stiff one, odeint up to kOdeintFixedSizeMax unknowns, where SUNDIALS' generic vector
// operations cost several times the right-hand side (odd block, 4 unknowns: 12,960
// instructions per ERKStep step, 842 of them the model's; odeint on a std::array: see
// bench/README.md), and ARKODE beyond, where they are a small part of the step.
//
// With KLU the integrator forms the Newton matrix M = I - gamma J itself (CVODE's and
// ARKStep's), in a pattern fixed per job (the model's with its diagonal; with_diagonal,
// linear_system).
//
// One Integrator belongs to one thread. Its SUNDIALS objects are built for the first model it
// runs and reinitialised (CVodeReInit / ERKStepReInit / ARKStepReInit) for every later run
// with the same state size and solver kind, so a sweep allocates once per thread, not once
// per job.
//
// The run loop visits the union of the sample grid {k sample_dt} and, when recording, the
// record grid {k record_dt}; times are computed as k * dt (never accumulated) so the grids are
// exactly the same for every job and thread. CVODE/ARKODE interpolate to each output time
// from their own steps (CV_NORMAL with a stop time at t_end), so sampling does not shorten the
// steps.
//
// Known traps of these versions handled here: the stop time survives CVodeReInit in 6.4.1 and
// must be set again after every ReInit; the default of 500 steps per call is far too few for
// long transients, so the per-call limit is the study's whole budget and the total is checked
// after every call.
#include "integrate.hpp"

#include "error.hpp"
#include "odeint_stepper.hpp"

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

namespace oddsweep {

namespace {

/// From this size on, a model with a sparse Jacobian gets KLU: SUNDIALS' dense LU is unblocked
/// and factors all n^2 entries where the lattices have ~10 per column (the ring of 12 and the
/// hexagon run faster with KLU; below 16 unknowns no study has been measured, so dense stays;
/// the timings: bench/README.md#measurements-behind-engine-constants).
constexpr std::size_t kSparseFromSize = 16;

/// KLU's fill-reducing ordering: 0 = AMD on the pattern of M + M^T (KLU's own default).
/// SUNDIALS' default is COLAMD (1), which orders for the pattern of M^T M: for M = I - gamma J
/// of a lattice, J = [[0, I], [A, B]] with A and B coupling neighbouring vertices both ways,
/// M^T M couples neighbours of neighbours, and COLAMD's factors come out larger: on the
/// lattices AMD's factors are smaller and need about 3 times fewer flops, which outweighs its
/// costlier analysis (once per job; the table is in
/// bench/README.md#measurements-behind-engine-constants). The ordering changes the factors and
/// so the results by rounding only.
constexpr int kKluOrdering = 0;

// ---- time inside the linear solver ---------------------------------------------------------
// SolverStats::linear_solver_seconds: the wall time of the linear solver's setup (dense LU or
// KLU factorisation of M = I - gamma J) and solve calls, measured in the run itself, because
// estimates from unit timings miss what the run pays (cold caches: a third of the real share
// on the odd wall). The solver's setup and solve entries of its ops table are replaced by
// these wrappers, which call the solver's own functions; a job runs on one thread from start
// to end, so a thread-local clock total read before and after the run belongs to that job.
// Two clock reads per call, far cheaper than a KLU solve or refactorisation (bench/README.md).
using Clock = std::chrono::steady_clock;
thread_local double linear_solver_seconds = 0.0;

template <int (*Setup)(SUNLinearSolver, SUNMatrix)>
int timed_setup(SUNLinearSolver solver, SUNMatrix matrix) {
  const auto start = Clock::now();
  const int flag = Setup(solver, matrix);
  linear_solver_seconds += std::chrono::duration<double>(Clock::now() - start).count();
  return flag;
}

template <int (*Solve)(SUNLinearSolver, SUNMatrix, N_Vector, N_Vector, sunrealtype)>
int timed_solve(SUNLinearSolver solver, SUNMatrix matrix, N_Vector x, N_Vector b,
                sunrealtype tolerance) {
  const auto start = Clock::now();
  const int flag = Solve(solver, matrix, x, b, tolerance);
  linear_solver_seconds += std::chrono::duration<double>(Clock::now() - start).count();
  return flag;
}

// ---- the implicit methods' weighted RMS norm ---------------------------------------------
// CVODE takes the norm of a correction or an error estimate several times a step (Newton's
// convergence test, the error test, the order selection). SUNDIALS' serial norm sums the
// squares in one chain of dependent additions, so it runs at the latency of an addition per
// component: 11 % of an odd-wall job (470 unknowns). Four partial sums, added pairwise at the
// end, run about four times as fast (bench/README.md#the-norm). They round differently from
// the one chain, so results move at the level of the tolerance's rounding, and they are the
// same for every thread count: the order of the sums is fixed by the vector's length alone.
// ARKODE's ERK keeps SUNDIALS' own norm, so the bare SUNDIALS benchmark loop stays
// bit-identical to the engine's arkode_erk runs.
sunrealtype weighted_square_sum(N_Vector x, N_Vector w) {
  const sunindextype n = NV_LENGTH_S(x);
  const double* a = NV_DATA_S(x);
  const double* b = NV_DATA_S(w);
  double sum[4] = {0.0, 0.0, 0.0, 0.0};
  sunindextype i = 0;
  for (; i + 4 <= n; i += 4) {
    for (int k = 0; k < 4; ++k) {
      const double p = a[i + k] * b[i + k];
      sum[k] += p * p;
    }
  }
  for (; i < n; ++i) {
    const double p = a[i] * b[i];
    sum[0] += p * p;
  }
  return (sum[0] + sum[1]) + (sum[2] + sum[3]);
}

sunrealtype weighted_rms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(weighted_square_sum(x, w) / static_cast<double>(NV_LENGTH_S(x)));
}

/// The norm the implicit methods' vectors use (CVODE's, ARKStep's DIRK): set on the state
/// before the solver clones its vectors from it.
void use_norm(N_Vector state, bool four_sums) {
  state->ops->nvwrmsnorm = four_sums ? weighted_rms_norm : N_VWrmsNorm_Serial;
  state->ops->nvwsqrsumlocal = four_sums ? weighted_square_sum : N_VWSqrSumLocal_Serial;
}

// ---- RAII owners of SUNDIALS handles -------------------------------------------------------
struct ContextDeleter {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct NonlinearSolverDeleter {
  void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};
struct ErkDeleter {
  void operator()(void* mem) const { ERKStepFree(&mem); }
};
using Context = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using Vector = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using Matrix = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinSolver = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;
using NonlinSolver =
    std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinearSolverDeleter>;
using CvodeMemory = std::unique_ptr<void, CvodeDeleter>;
using ErkMemory = std::unique_ptr<void, ErkDeleter>;
struct ArkDeleter {
  void operator()(void* mem) const { ARKStepFree(&mem); }
};
using ArkMemory = std::unique_ptr<void, ArkDeleter>;

enum class JacobianKind { none, dense_analytic, dense_from_sparse, sparse };

/// The pattern KLU factors: the model's with every diagonal entry added. CVODE forms
/// M = I - gamma J in place (SUNMatScaleAddI_Sparse), and where J's pattern lacks a diagonal
/// entry SUNDIALS 6.4 inserts it by shifting the arrays, or, when the matrix has no room,
/// allocates a new one: at every linear setup, O(nnz) and more than KLU's refactorisation of
/// the hexagon (28 unknowns, whose 4 quadrature columns are empty: 7% of the study's time).
/// `slot[k]` is where the model's entry k lies in `pattern`; empty when the model's pattern
/// has its diagonal already (then both are the same). `diagonal[c]`: the entry (c, c).
struct SolverPattern {
  SparsityPattern pattern;
  std::vector<std::int64_t> slot;
  std::vector<std::int64_t> diagonal;
};

SolverPattern with_diagonal(const SparsityPattern& model) {
  SolverPattern s;
  SparsityPattern& p = s.pattern;
  p.size = model.size;
  p.col_start.assign(model.size + 1, 0);
  bool complete = true;
  for (std::size_t c = 0; c < model.size; ++c) {
    const auto begin = model.row_index.begin() + model.col_start[c];
    const auto end = model.row_index.begin() + model.col_start[c + 1];
    const auto diagonal = std::lower_bound(begin, end, static_cast<std::int64_t>(c));
    const bool present = diagonal != end && *diagonal == static_cast<std::int64_t>(c);
    complete = complete && present;
    for (auto it = begin; it != end; ++it) {
      if (it == diagonal && !present) p.row_index.push_back(static_cast<std::int64_t>(c));
      s.slot.push_back(static_cast<std::int64_t>(p.row_index.size()));
      p.row_index.push_back(*it);
    }
    if (diagonal == end && !present) p.row_index.push_back(static_cast<std::int64_t>(c));
    p.col_start[c + 1] = static_cast<std::int64_t>(p.row_index.size());
  }
  if (complete) s.slot.clear();
  for (std::size_t c = 0; c < p.size; ++c) {
    const auto begin = p.row_index.begin() + p.col_start[c];
    const auto end = p.row_index.begin() + p.col_start[c + 1];
    s.diagonal.push_back(std::lower_bound(begin, end, static_cast<std::int64_t>(c)) -
                         p.row_index.begin());
  }
  return s;
}

/// The method a run of a model of `size` unknowns takes (see the top of this file).
Method resolve_method(Method method, std::size_t size, bool stiff) {
  if (method != Method::automatic) return method;
  if (stiff) return Method::cvode_bdf;
  return size <= detail::kOdeintFixedSizeMax ? Method::odeint_dopri5 : Method::arkode_erk;
}

bool all_finite(std::span<const double> v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

}  // namespace

struct Integrator::Impl {
  IntegratorSettings settings;
  Context context;

  // The solver set-up the current memory was built for.
  Method method = Method::cvode_bdf;  ///< resolved: never automatic
  std::size_t size = 0;
  std::size_t roots = 0;
  JacobianKind jacobian = JacobianKind::none;
  std::size_t nonzeros = 0;
  Vector state;
  Matrix matrix;
  LinSolver linear_solver;
  NonlinSolver nonlinear_solver;
  CvodeMemory cvode;
  ErkMemory erk;
  ArkMemory dirk;  ///< arkode_dirk: ARKStep with an implicit table only
  std::unique_ptr<detail::OdeintStepper> odeint;

  // The run in progress (read by the C callbacks through user data).
  const Model* model = nullptr;
  std::optional<SparsityPattern> pattern;
  SolverPattern solver_pattern;  ///< JacobianKind::sparse only
  std::vector<double> sparse_values;  ///< the model's Jacobian, in its pattern
  long jacobian_evaluations = 0;      ///< of the run, by linear_system (sparse)
  std::string callback_error;  ///< exception text from the model inside a callback
  std::string solver_message;  ///< last message of SUNDIALS' error handler
  Integrator::AbandonCheck abandon = nullptr;

  explicit Impl(const IntegratorSettings& s) : settings(s) {
    SUNContext ctx = nullptr;
    if (SUNContext_Create(nullptr, &ctx) != 0) throw IntegrationError("SUNContext_Create failed");
    context.reset(ctx);
  }

  // ---- callbacks ---------------------------------------------------------------------------
  static int rhs(double t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      const std::size_t n = self->size;
      self->model->rhs(t, {N_VGetArrayPointer(y), n}, {N_VGetArrayPointer(ydot), n});
      return 0;
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
  }

  static int roots_fn(double t, N_Vector y, double* g, void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      self->model->events(t, {N_VGetArrayPointer(y), self->size}, {g, self->roots});
      return 0;
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
  }

  static int jacobian_fn(double t, N_Vector y, N_Vector, SUNMatrix jac, void* user, N_Vector,
                         N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    try {
      const std::size_t n = self->size;
      std::span<const double> ys{N_VGetArrayPointer(y), n};
      const auto ni = static_cast<Eigen::Index>(n);
      switch (self->jacobian) {
        case JacobianKind::dense_analytic: {
          Eigen::Map<Eigen::MatrixXd> J(SM_DATA_D(jac), ni, ni);
          self->model->dense_jacobian(t, ys, J);
          break;
        }
        case JacobianKind::dense_from_sparse: {
          self->model->sparse_jacobian(t, ys, self->sparse_values);
          Eigen::Map<Eigen::MatrixXd> J(SM_DATA_D(jac), ni, ni);
          J.setZero();
          const auto& p = *self->pattern;
          for (std::size_t c = 0; c < n; ++c) {
            for (auto k = p.col_start[c]; k < p.col_start[c + 1]; ++k) {
              J(p.row_index[static_cast<std::size_t>(k)], static_cast<Eigen::Index>(c)) =
                  self->sparse_values[static_cast<std::size_t>(k)];
            }
          }
          break;
        }
        case JacobianKind::sparse:  // linear_system
        case JacobianKind::none: return -1;
      }
      return 0;
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
  }

  /// KLU's Newton matrix M = I - gamma J, written into the matrix's fixed pattern (set by
  /// prepare()), J evaluated when CVODE does not let the last one be reused (jok false). It
  /// replaces CVODE's own linear system function, which zeroes the whole matrix (values,
  /// row indices and column starts), has the Jacobian written, copies it into a saved
  /// matrix (or back from it), then scales and adds I: five passes over the entries where
  /// this makes one (the hexagon: 7% of the study's time; the same values to the bit).
  static int linear_system(double t, N_Vector y, N_Vector, SUNMatrix matrix, sunbooleantype jok,
                           sunbooleantype* jcur, double gamma, void* user, N_Vector, N_Vector,
                           N_Vector) {
    auto* self = static_cast<Impl*>(user);
    try {
      if (!jok) {
        self->model->sparse_jacobian(t, {N_VGetArrayPointer(y), self->size}, self->sparse_values);
        ++self->jacobian_evaluations;
      }
      *jcur = jok ? SUNFALSE : SUNTRUE;
      const SolverPattern& s = self->solver_pattern;
      const std::vector<double>& J = self->sparse_values;
      double* m = SM_DATA_S(matrix);
      if (s.slot.empty()) {
        for (std::size_t k = 0; k < J.size(); ++k) m[k] = -gamma * J[k];
      } else {
        std::fill(m, m + s.pattern.nonzeros(), 0.0);
        for (std::size_t k = 0; k < J.size(); ++k) m[s.slot[k]] = -gamma * J[k];
      }
      for (const std::int64_t d : s.diagonal) m[d] += 1.0;
      return 0;
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
  }

  static void error_handler(int, const char* module, const char* function, char* msg,
                            void* user) {
    static_cast<Impl*>(user)->solver_message =
        std::string(module) + "::" + function + ": " + msg;
  }

  // ---- set-up ------------------------------------------------------------------------------
  JacobianKind choose_jacobian(const Model& m, std::size_t n) {
    pattern = m.sparsity();
    if (method != Method::cvode_bdf && method != Method::arkode_dirk) return JacobianKind::none;
    const bool want_sparse =
        settings.linear_solver == LinearSolver::sparse ||
        (settings.linear_solver == LinearSolver::automatic && n >= kSparseFromSize);
    if (pattern && want_sparse) return JacobianKind::sparse;
    if (settings.linear_solver == LinearSolver::sparse) {
      throw IntegrationError("linear_solver: sparse requested but the model has no sparse "
                             "Jacobian (use dense or automatic)");
    }
    if (m.has_dense_jacobian()) return JacobianKind::dense_analytic;
    if (pattern) return JacobianKind::dense_from_sparse;
    return JacobianKind::none;
  }

  void check(int flag, const char* what) const {
    if (flag < 0) {
      throw IntegrationError(std::string(what) + " failed (flag " + std::to_string(flag) +
                             (solver_message.empty() ? "" : ": " + solver_message) + ")");
    }
  }

  /// Builds or reinitialises the solver for `m`, with y(0) already in `state`.
  void prepare(const Model& m, std::size_t n, std::size_t nroots, std::span<const int> dirs,
               Method run_method) {
    if (run_method != method) {
      cvode.reset();
      erk.reset();
      dirk.reset();
      odeint.reset();
      method = run_method;
    }
    const JacobianKind kind = choose_jacobian(m, n);
    if (pattern) sparse_values.resize(pattern->nonzeros());
    if (kind == JacobianKind::sparse) solver_pattern = with_diagonal(*pattern);
    const std::size_t nnz = kind == JacobianKind::sparse ? solver_pattern.pattern.nonzeros() : 0;
    const bool reuse = (cvode || erk || dirk) && n == size && kind == jacobian &&
                       (kind != JacobianKind::sparse || nnz == nonzeros);
    size = n;
    jacobian = kind;
    nonzeros = nnz;
    if (method == Method::odeint_dopri5) {
      if (!odeint || odeint->size() != n) odeint = detail::make_odeint_dopri5(n, settings);
      odeint->start(m, {N_VGetArrayPointer(state.get()), n}, nroots, dirs);
    } else if (method == Method::arkode_erk) {
      if (reuse) {
        check(ERKStepReInit(erk.get(), rhs, 0.0, state.get()), "ERKStepReInit");
      } else {
        build_erk();
      }
      arm<ERKStepSetStopTime, ERKStepRootInit, ERKStepSetRootDirection>(erk.get(), nroots, dirs,
                                                                         "ERKStep");
    } else if (method == Method::arkode_dirk) {
      if (reuse) {
        check(ARKStepReInit(dirk.get(), nullptr, rhs, 0.0, state.get()), "ARKStepReInit");
      } else {
        build_dirk(n);
      }
      write_pattern();
      arm<ARKStepSetStopTime, ARKStepRootInit, ARKStepSetRootDirection>(dirk.get(), nroots,
                                                                         dirs, "ARKStep");
    } else {
      if (reuse) {
        check(CVodeReInit(cvode.get(), 0.0, state.get()), "CVodeReInit");
      } else {
        build_cvode(n);
      }
      write_pattern();
      arm<CVodeSetStopTime, CVodeRootInit, CVodeSetRootDirection>(cvode.get(), nroots, dirs,
                                                                   "CVode");
    }
    roots = nroots;
  }

  /// The stop time and the event functions, set after every (re)initialisation (ReInit
  /// forgets the stop time): the three SUNDIALS solvers have the same three calls.
  template <auto SetStopTime, auto RootInit, auto SetRootDirection>
  void arm(void* mem, std::size_t nroots, std::span<const int> dirs, const std::string& solver) {
    check(SetStopTime(mem, settings.t_end), (solver + "SetStopTime").c_str());
    check(RootInit(mem, static_cast<int>(nroots), nroots ? roots_fn : nullptr),
          (solver + "RootInit").c_str());
    if (nroots) {
      check(SetRootDirection(mem, const_cast<int*>(dirs.data())),
            (solver + "SetRootDirection").c_str());
    }
  }

  /// KLU's matrix gets the pattern linear_system writes into; the run's Jacobian count starts.
  void write_pattern() {
    jacobian_evaluations = 0;
    if (jacobian != JacobianKind::sparse) return;
    const SparsityPattern& p = solver_pattern.pattern;
    std::copy(p.col_start.begin(), p.col_start.end(), SM_INDEXPTRS_S(matrix.get()));
    std::copy(p.row_index.begin(), p.row_index.end(), SM_INDEXVALS_S(matrix.get()));
  }

  /// The Newton matrix and its direct solver, shared by cvode_bdf and arkode_dirk: KLU on the
  /// model's pattern with its diagonal, else SUNDIALS' dense LU.
  void build_linear_solver(std::size_t n) {
    const auto sn = static_cast<sunindextype>(n);
    if (jacobian == JacobianKind::sparse) {
      matrix.reset(SUNSparseMatrix(sn, sn, static_cast<sunindextype>(nonzeros), CSC_MAT,
                                   context.get()));
      if (!matrix) throw IntegrationError("SUNSparseMatrix failed");
      linear_solver.reset(SUNLinSol_KLU(state.get(), matrix.get(), context.get()));
      if (!linear_solver) throw IntegrationError("SUNLinSol_KLU failed");
      check(SUNLinSol_KLUSetOrdering(linear_solver.get(), kKluOrdering),
            "SUNLinSol_KLUSetOrdering");
      linear_solver->ops->setup = timed_setup<SUNLinSolSetup_KLU>;
      linear_solver->ops->solve = timed_solve<SUNLinSolSolve_KLU>;
    } else {
      matrix.reset(SUNDenseMatrix(sn, sn, context.get()));
      if (!matrix) throw IntegrationError("SUNDenseMatrix failed");
      linear_solver.reset(SUNLinSol_Dense(state.get(), matrix.get(), context.get()));
      if (!linear_solver) throw IntegrationError("SUNLinSol_Dense failed");
      linear_solver->ops->setup = timed_setup<SUNLinSolSetup_Dense>;
      linear_solver->ops->solve = timed_solve<SUNLinSolSolve_Dense>;
    }
  }

  /// ARKStep's linear system function has the mass matrix as an extra argument (the identity
  /// here): the same Newton matrix M = I - gamma J as CVODE's.
  static int dirk_linear_system(double t, N_Vector y, N_Vector fy, SUNMatrix matrix, SUNMatrix,
                                sunbooleantype jok, sunbooleantype* jcur, double gamma,
                                void* user, N_Vector tmp1, N_Vector tmp2, N_Vector tmp3) {
    return linear_system(t, y, fy, matrix, jok, jcur, gamma, user, tmp1, tmp2, tmp3);
  }

  void build_dirk(std::size_t n) {
    dirk.reset();
    linear_solver.reset();
    matrix.reset();
    use_norm(state.get(), true);
    dirk.reset(ARKStepCreate(nullptr, rhs, 0.0, state.get(), context.get()));
    if (!dirk) throw IntegrationError("ARKStepCreate failed");
    void* mem = dirk.get();
    check(ARKStepSetErrHandlerFn(mem, error_handler, this), "ARKStepSetErrHandlerFn");
    check(ARKStepSetUserData(mem, this), "ARKStepSetUserData");
    check(ARKStepSStolerances(mem, settings.rtol, settings.atol), "ARKStepSStolerances");
    check(ARKStepSetMaxNumSteps(mem, settings.max_steps), "ARKStepSetMaxNumSteps");
    check(ARKStepSetTableNum(mem, ARKODE_ARK436L2SA_DIRK_6_3_4, ARKODE_ERK_NONE),
          "ARKStepSetTableNum");
    build_linear_solver(n);
    check(ARKStepSetLinearSolver(mem, linear_solver.get(), matrix.get()),
          "ARKStepSetLinearSolver");
    if (jacobian == JacobianKind::sparse) {
      check(ARKStepSetLinSysFn(mem, dirk_linear_system), "ARKStepSetLinSysFn");
    } else if (jacobian != JacobianKind::none) {
      check(ARKStepSetJacFn(mem, jacobian_fn), "ARKStepSetJacFn");
    }
  }

  void build_erk() {
    use_norm(state.get(), false);
    erk.reset(ERKStepCreate(rhs, 0.0, state.get(), context.get()));
    if (!erk) throw IntegrationError("ERKStepCreate failed");
    check(ERKStepSetErrHandlerFn(erk.get(), error_handler, this), "ERKStepSetErrHandlerFn");
    check(ERKStepSetUserData(erk.get(), this), "ERKStepSetUserData");
    check(ERKStepSStolerances(erk.get(), settings.rtol, settings.atol), "ERKStepSStolerances");
    check(ERKStepSetMaxNumSteps(erk.get(), settings.max_steps), "ERKStepSetMaxNumSteps");
    check(ERKStepSetTableNum(erk.get(), ARKODE_DORMAND_PRINCE_7_4_5), "ERKStepSetTableNum");
  }

  void build_cvode(std::size_t n) {
    cvode.reset();
    linear_solver.reset();
    nonlinear_solver.reset();
    matrix.reset();
    const int lmm = method == Method::cvode_adams ? CV_ADAMS : CV_BDF;
    cvode.reset(CVodeCreate(lmm, context.get()));
    if (!cvode) throw IntegrationError("CVodeCreate failed");
    void* mem = cvode.get();
    check(CVodeSetErrHandlerFn(mem, error_handler, this), "CVodeSetErrHandlerFn");
    use_norm(state.get(), true);
    check(CVodeInit(mem, rhs, 0.0, state.get()), "CVodeInit");
    check(CVodeSetUserData(mem, this), "CVodeSetUserData");
    check(CVodeSStolerances(mem, settings.rtol, settings.atol), "CVodeSStolerances");
    check(CVodeSetMaxNumSteps(mem, settings.max_steps), "CVodeSetMaxNumSteps");
    if (method == Method::cvode_adams) {
      nonlinear_solver.reset(SUNNonlinSol_FixedPoint(state.get(), 0, context.get()));
      if (!nonlinear_solver) throw IntegrationError("SUNNonlinSol_FixedPoint failed");
      check(CVodeSetNonlinearSolver(mem, nonlinear_solver.get()), "CVodeSetNonlinearSolver");
      return;
    }
    build_linear_solver(n);
    check(CVodeSetLinearSolver(mem, linear_solver.get(), matrix.get()), "CVodeSetLinearSolver");
    if (jacobian == JacobianKind::sparse) {
      check(CVodeSetLinSysFn(mem, linear_system), "CVodeSetLinSysFn");
    } else if (jacobian != JacobianKind::none) {
      check(CVodeSetJacFn(mem, jacobian_fn), "CVodeSetJacFn");
    }
  }

  // ---- one run -----------------------------------------------------------------------------
  /// Advances to tout; returns the SUNDIALS flag and the time reached.
  int advance(double tout, double& t) {
    if (odeint) {
      try {
        switch (odeint->advance(tout, {N_VGetArrayPointer(state.get()), size}, t)) {
          case detail::OdeintStepper::Reached::output: return CV_SUCCESS;
          case detail::OdeintStepper::Reached::event: return CV_ROOT_RETURN;
          case detail::OdeintStepper::Reached::step_budget: return CV_TOO_MUCH_WORK;
        }
      } catch (const IntegrationError& e) {
        solver_message = e.what();
      } catch (const std::exception& e) {
        callback_error = e.what();
      }
      return CV_ERR_FAILURE;
    }
    if (erk) return ERKStepEvolve(erk.get(), tout, state.get(), &t, ARK_NORMAL);
    if (dirk) return ARKStepEvolve(dirk.get(), tout, state.get(), &t, ARK_NORMAL);
    return CVode(cvode.get(), tout, state.get(), &t, CV_NORMAL);
  }

  long steps_taken() const {
    long steps = 0;
    if (odeint) steps = odeint->steps();
    else if (erk) ERKStepGetNumSteps(erk.get(), &steps);
    else if (dirk) ARKStepGetNumSteps(dirk.get(), &steps);
    else CVodeGetNumSteps(cvode.get(), &steps);
    return steps;
  }

  void roots_found(std::vector<int>& found) const {
    if (odeint) odeint->events_found(found);
    else if (erk) ERKStepGetRootInfo(erk.get(), found.data());
    else if (dirk) ARKStepGetRootInfo(dirk.get(), found.data());
    else CVodeGetRootInfo(cvode.get(), found.data());
  }

  SolverStats statistics() const {
    SolverStats s;
    if (odeint) {
      s.steps = odeint->steps();
      s.rhs_evaluations = odeint->rhs_evaluations();
      s.root_evaluations = odeint->event_evaluations();
      return s;
    }
    if (erk) {
      long explicit_evals = 0;
      long implicit_evals = 0;
      ERKStepGetNumSteps(erk.get(), &s.steps);
      ERKStepGetNumRhsEvals(erk.get(), &explicit_evals);
      ERKStepGetNumErrTestFails(erk.get(), &s.error_test_failures);
      // ARKODE's count of event evaluations is uninitialised memory after ERKStepRootInit /
      // ARKStepRootInit with no event functions: asked only when there are events.
      if (roots) ERKStepGetNumGEvals(erk.get(), &s.root_evaluations);
      s.rhs_evaluations = explicit_evals + implicit_evals;
      return s;
    }
    if (dirk) {
      void* mem = dirk.get();
      long explicit_evals = 0;
      ARKStepGetNumSteps(mem, &s.steps);
      ARKStepGetNumRhsEvals(mem, &explicit_evals, &s.rhs_evaluations);
      ARKStepGetNumErrTestFails(mem, &s.error_test_failures);
      ARKStepGetNumNonlinSolvConvFails(mem, &s.nonlinear_failures);
      if (roots) ARKStepGetNumGEvals(mem, &s.root_evaluations);  // as ERKStep's
      ARKStepGetNumLinSolvSetups(mem, &s.linear_setups);
      if (jacobian == JacobianKind::sparse) {
        s.jacobian_evaluations = jacobian_evaluations;  // ARKODE counts only its own
      } else {
        ARKStepGetNumJacEvals(mem, &s.jacobian_evaluations);
      }
      return s;
    }
    void* mem = cvode.get();
    CVodeGetNumSteps(mem, &s.steps);
    CVodeGetNumRhsEvals(mem, &s.rhs_evaluations);
    CVodeGetNumErrTestFails(mem, &s.error_test_failures);
    CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_failures);
    CVodeGetNumGEvals(mem, &s.root_evaluations);
    if (linear_solver) {
      if (jacobian == JacobianKind::sparse) {
        s.jacobian_evaluations = jacobian_evaluations;  // CVODE counts only its own
      } else {
        CVodeGetNumJacEvals(mem, &s.jacobian_evaluations);
      }
      CVodeGetNumLinSolvSetups(mem, &s.linear_setups);
    }
    return s;
  }
};

Integrator::Integrator(const IntegratorSettings& settings)
    : impl_(std::make_unique<Impl>(settings)) {}
Integrator::~Integrator() = default;
const IntegratorSettings& Integrator::settings() const { return impl_->settings; }
void Integrator::set_abandon_check(AbandonCheck check) { impl_->abandon = check; }

RunResult Integrator::run(const Model& model, const ModelInfo& info, bool record_series) {
  Impl& d = *impl_;
  const IntegratorSettings& s = d.settings;
  RunResult result;
  result.observables.assign(info.observables.size(), std::numeric_limits<double>::quiet_NaN());
  d.model = &model;
  d.callback_error.clear();
  d.solver_message.clear();
  const double linear_solver_seconds_before = linear_solver_seconds;

  auto fail = [&](JobStatus status, std::string message, double t) {
    result.status = status;
    result.message = std::move(message);
    result.t_final = t;
    std::fill(result.observables.begin(), result.observables.end(),
              std::numeric_limits<double>::quiet_NaN());
    return result;
  };

  std::size_t n = 0;
  std::unique_ptr<Observer> observer;
  std::vector<int> directions;
  std::size_t series_width = 0;
  for (const auto& q : info.series) series_width += q.width;
  try {
    n = model.state_size();
    if (n == 0) {  // a closed-form model (theory curves): evaluated, not integrated
      model.observer()->finish(result.observables);
      result.status = JobStatus::ok;
      return result;
    }
    if (!d.state || static_cast<std::size_t>(N_VGetLength(d.state.get())) != n) {
      d.state.reset(N_VNew_Serial(static_cast<sunindextype>(n), d.context.get()));
      if (!d.state) return fail(JobStatus::solver_failure, "N_VNew_Serial failed", 0.0);
      // Fused vector operations: one pass for the linear combinations of a Runge-Kutta stage
      // instead of chained N_VLinearSum calls (fewer instructions per ERK step, results
      // bit-identical: bench/README.md#measurements-behind-engine-constants).
      N_VEnableFusedOps_Serial(d.state.get(), SUNTRUE);
      d.cvode.reset();
      d.erk.reset();
      d.dirk.reset();
      d.odeint.reset();
    }
    std::span<double> y{N_VGetArrayPointer(d.state.get()), n};
    model.initial_state(y);
    if (!all_finite(y)) return fail(JobStatus::non_finite, "initial state is not finite", 0.0);
    for (const auto& e : info.events) directions.push_back(e.direction);
    d.prepare(model, n, info.events.size(), directions, resolve_method(s.method, n, info.stiff));
    observer = model.observer();
  } catch (const IntegrationError& e) {
    return fail(JobStatus::solver_failure, e.what(), 0.0);
  } catch (const std::exception& e) {
    return fail(JobStatus::model_failure, e.what(), 0.0);
  }

  std::span<const double> y{N_VGetArrayPointer(d.state.get()), n};
  std::vector<double> series_row(series_width);
  std::vector<int> found(info.events.size());
  long sample_k = 0;
  long record_k = 0;
  const bool recording = record_series && series_width > 0;
  double t = 0.0;
  bool window_open = true;

  try {
    // Visits time t: hands the state to the observer and recorder if t is on their grids.
    auto visit = [&](double time, bool on_sample, bool on_record) {
      if (on_sample) window_open = observer->sample(time, y);
      if (on_record) {
        model.series(time, y, series_row);
        result.series.insert(result.series.end(), series_row.begin(), series_row.end());
        result.series_times.push_back(time);
      }
    };
    visit(0.0, true, recording);
    ++sample_k;
    ++record_k;
    while (window_open && t < s.t_end) {
      const double next_sample = std::min(static_cast<double>(sample_k) * s.sample_dt, s.t_end);
      const double next_record = recording
                                     ? std::min(static_cast<double>(record_k) * s.record_dt, s.t_end)
                                     : kInfinity;
      const double tout = std::min(next_sample, next_record);
      const int flag = d.advance(tout, t);
      if (flag < 0) {
        if (!d.callback_error.empty()) {
          return fail(JobStatus::model_failure, d.callback_error, t);
        }
        const bool budget = flag == CV_TOO_MUCH_WORK;
        return fail(budget ? JobStatus::too_many_steps : JobStatus::solver_failure,
                    (budget ? "max_steps (" + std::to_string(s.max_steps) + ") reached at t = " +
                                  std::to_string(t) + " s; raise integrator.max_steps"
                            : "integration failed at t = " + std::to_string(t) + " s: " +
                                  d.solver_message),
                    t);
      }
      if (!all_finite(y)) {
        return fail(JobStatus::non_finite,
                    "state became non-finite at t = " + std::to_string(t) + " s", t);
      }
      if (d.steps_taken() > s.max_steps) {
        return fail(JobStatus::too_many_steps,
                    "max_steps (" + std::to_string(s.max_steps) + ") reached at t = " +
                        std::to_string(t) + " s; raise integrator.max_steps",
                    t);
      }
      if (d.abandon && d.abandon()) {
        return fail(JobStatus::interrupted, "abandoned at t = " + std::to_string(t) +
                    " s on a stop request", t);
      }
      if (flag == CV_ROOT_RETURN) {  // ARK_ROOT_RETURN has the same value
        d.roots_found(found);
        bool terminal = false;
        for (std::size_t k = 0; k < found.size(); ++k) {
          if (found[k] == 0) continue;
          observer->event(k, t, y);
          terminal = terminal || info.events[k].terminal;
        }
        if (terminal) break;
        continue;  // the same output time is still ahead
      }
      const bool on_sample = t == next_sample;
      const bool on_record = recording && t == next_record;
      visit(t, on_sample, on_record);
      if (on_sample) ++sample_k;
      if (on_record) ++record_k;
    }
    result.t_final = t;
    result.stats = d.statistics();
    result.stats.linear_solver_seconds = linear_solver_seconds - linear_solver_seconds_before;
    observer->finish(result.observables);
  } catch (const std::exception& e) {
    return fail(JobStatus::model_failure, e.what(), t);
  }
  result.status = JobStatus::ok;
  return result;
}

}  // namespace oddsweep
