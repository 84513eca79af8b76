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
// ARKStep's), in a pattern fixed per job (sparse_newton.hpp, linear_system).
//
// Each method is one backend object with the same operations (class Backend: start a run,
// advance, steps, roots found, statistics): Cvode (BDF, Adams), Erk, Dirk and Odeint. They
// share one Workspace (context, state vector, callbacks, error texts) and the implicit ones a
// NewtonSystem each (the Newton matrix and its dense or KLU solver).
//
// One Integrator belongs to one thread and holds the backend of its last run's method, replaced
// when the method changes. A backend builds its solver memory for a run and reinitialises it
// (CVodeReInit / ERKStepReInit / ARKStepReInit) for every later run of the same shape (state
// size, Jacobian kind, KLU pattern size), so a sweep allocates once per thread and shape, not
// once per job; any other shape rebuilds it.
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
#include "evaluate.hpp"
#include "odeint_stepper.hpp"
#include "sparse_newton.hpp"
#include "sundials_handles.hpp"

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
#include <cvodes/cvodes.h>  // CVODES, the superset CVODE the orbit layer shares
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

// ---- RAII owners of SUNDIALS handles (sundials_handles.hpp; ARKODE's here) ----------------
using sundials::Context;
using sundials::CvodeMemory;
using sundials::LinSolver;
using sundials::Matrix;
using sundials::NonlinSolver;
using sundials::Vector;
struct ErkDeleter {
  void operator()(void* mem) const { ERKStepFree(&mem); }
};
using ErkMemory = std::unique_ptr<void, ErkDeleter>;
struct ArkDeleter {
  void operator()(void* mem) const { ARKStepFree(&mem); }
};
using ArkMemory = std::unique_ptr<void, ArkDeleter>;

enum class JacobianKind { none, dense_analytic, dense_from_sparse, sparse };

/// The method a run of a model of `size` unknowns takes (see the top of this file).
Method resolve_method(Method method, std::size_t size, bool stiff) {
  if (method != Method::automatic) return method;
  if (stiff) return Method::cvode_bdf;
  return size <= detail::kOdeintFixedSizeMax ? Method::odeint_dopri5 : Method::arkode_erk;
}

bool all_finite(std::span<const double> v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// ---- what every backend shares -------------------------------------------------------------
/// What a solver's memory was built for: a run of the same shape reinitialises it (ReInit),
/// any other rebuilds it. Size 0: nothing built (every run has at least one unknown).
struct Shape {
  std::size_t size = 0;
  JacobianKind jacobian = JacobianKind::none;
  std::size_t nonzeros = 0;  ///< of KLU's pattern (JacobianKind::sparse only)
  bool operator==(const Shape&) const = default;
};

struct NewtonSystem;

/// The pieces every backend shares, and what the solvers' C callbacks read through their user
/// data: the SUNDIALS context, the state vector (y(0) when a run starts, the state at the time
/// reached after every advance), the run's model, size and event count, and the error texts
/// of the model and of SUNDIALS.
struct Workspace {
  explicit Workspace(const IntegratorSettings& s) : settings(s) {
    SUNContext ctx = nullptr;
    if (SUNContext_Create(nullptr, &ctx) != 0) throw IntegrationError("SUNContext_Create failed");
    context.reset(ctx);
  }

  IntegratorSettings settings;
  Context context;
  Vector state;
  const Model* model = nullptr;
  std::size_t size = 0;   ///< the run's number of unknowns
  std::size_t roots = 0;  ///< the run's number of event functions
  /// The Newton system of the implicit backend alive, which owns it (there is one backend at
  /// a time); read by the Jacobian callbacks.
  NewtonSystem* newton = nullptr;
  std::string callback_error;  ///< exception text from the model inside a callback
  std::string solver_message;  ///< last message of SUNDIALS' error handler

  /// A state vector of n unknowns; the one there is kept while n stays.
  void size_state(std::size_t n) {
    if (state && static_cast<std::size_t>(N_VGetLength(state.get())) == n) return;
    state.reset(N_VNew_Serial(static_cast<sunindextype>(n), context.get()));
    if (!state) throw IntegrationError("N_VNew_Serial failed");
    // Fused vector operations: one pass for the linear combinations of a Runge-Kutta stage
    // instead of chained N_VLinearSum calls (fewer instructions per ERK step, results
    // bit-identical: bench/README.md#measurements-behind-engine-constants).
    N_VEnableFusedOps_Serial(state.get(), SUNTRUE);
  }

  std::span<double> y() const { return {N_VGetArrayPointer(state.get()), size}; }

  void check(int flag, const char* what) const {
    if (flag < 0) {
      throw IntegrationError(std::string(what) + " failed (flag " + std::to_string(flag) +
                             (solver_message.empty() ? "" : ": " + solver_message) + ")");
    }
  }

  /// The stop time and the event functions, set after every (re)initialisation (ReInit
  /// forgets the stop time): the three SUNDIALS solvers have the same three calls.
  template <auto SetStopTime, auto RootInit, auto SetRootDirection>
  void arm(void* mem, std::span<const int> directions, const std::string& solver) const {
    check(SetStopTime(mem, settings.t_end), (solver + "SetStopTime").c_str());
    check(RootInit(mem, static_cast<int>(roots), roots ? roots_fn : nullptr),
          (solver + "RootInit").c_str());
    if (roots) {
      check(SetRootDirection(mem, const_cast<int*>(directions.data())),
            (solver + "SetRootDirection").c_str());
    }
  }

  static int rhs(double t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Workspace*>(user);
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
    auto* self = static_cast<Workspace*>(user);
    try {
      self->model->events(t, {N_VGetArrayPointer(y), self->size}, {g, self->roots});
      return 0;
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
  }

  static void error_handler(int, const char* module, const char* function, char* msg, void* user) {
    static_cast<Workspace*>(user)->solver_message =
        std::string(module) + "::" + function + ": " + msg;
  }
};

/// The Newton matrix M = I - gamma J of the implicit backends (cvode_bdf, arkode_dirk) and its
/// direct solver: KLU on the model's pattern with its diagonal, else SUNDIALS' dense LU, J
/// from the model (dense, or its sparse entries scattered) or else SUNDIALS' difference
/// quotients.
struct NewtonSystem {
  JacobianKind jacobian = JacobianKind::none;
  std::optional<SparsityPattern> pattern;  ///< the model's
  SolverPattern solver_pattern;            ///< JacobianKind::sparse only
  std::vector<double> sparse_values;       ///< the model's Jacobian, in its pattern
  long jacobian_evaluations = 0;           ///< of the run, by linear_system (sparse)
  Matrix matrix;
  LinSolver linear_solver;

  /// The Jacobian a run of `m` (n unknowns) takes, and the shape of the solver it needs.
  Shape choose(const Model& m, std::size_t n, const IntegratorSettings& settings) {
    pattern = m.sparsity();
    const bool want_sparse =
        settings.linear_solver == LinearSolver::sparse ||
        (settings.linear_solver == LinearSolver::automatic && n >= kSparseFromSize);
    JacobianKind kind = JacobianKind::none;
    if (pattern && want_sparse) {
      kind = JacobianKind::sparse;
    } else if (settings.linear_solver == LinearSolver::sparse) {
      throw IntegrationError(
          "linear_solver: sparse requested but the model has no sparse "
          "Jacobian (use dense or automatic)");
    } else if (m.has_dense_jacobian()) {
      kind = JacobianKind::dense_analytic;
    } else if (pattern) {
      kind = JacobianKind::dense_from_sparse;
    }
    if (pattern) sparse_values.resize(pattern->nonzeros());
    if (kind == JacobianKind::sparse) solver_pattern = with_diagonal(*pattern);
    jacobian = kind;
    return {n, kind, kind == JacobianKind::sparse ? solver_pattern.pattern.nonzeros() : 0};
  }

  /// Builds the matrix and its solver for `shape` and gives them, with the Jacobian, to the
  /// solver memory `mem` (CVODE's or ARKStep's calls, whose names begin with `solver`).
  template <auto SetLinearSolver, auto SetLinSysFn, auto SetJacFn, auto LinearSystemFn>
  void attach(const Workspace& w, void* mem, const Shape& shape, const std::string& solver) {
    const auto sn = static_cast<sunindextype>(shape.size);
    SUNContext ctx = w.context.get();
    if (jacobian == JacobianKind::sparse) {
      matrix.reset(
          SUNSparseMatrix(sn, sn, static_cast<sunindextype>(shape.nonzeros), CSC_MAT, ctx));
      if (!matrix) throw IntegrationError("SUNSparseMatrix failed");
      linear_solver.reset(SUNLinSol_KLU(w.state.get(), matrix.get(), ctx));
      if (!linear_solver) throw IntegrationError("SUNLinSol_KLU failed");
      w.check(SUNLinSol_KLUSetOrdering(linear_solver.get(), kKluOrdering),
              "SUNLinSol_KLUSetOrdering");
      linear_solver->ops->setup = timed_setup<SUNLinSolSetup_KLU>;
      linear_solver->ops->solve = timed_solve<SUNLinSolSolve_KLU>;
    } else {
      matrix.reset(SUNDenseMatrix(sn, sn, ctx));
      if (!matrix) throw IntegrationError("SUNDenseMatrix failed");
      linear_solver.reset(SUNLinSol_Dense(w.state.get(), matrix.get(), ctx));
      if (!linear_solver) throw IntegrationError("SUNLinSol_Dense failed");
      linear_solver->ops->setup = timed_setup<SUNLinSolSetup_Dense>;
      linear_solver->ops->solve = timed_solve<SUNLinSolSolve_Dense>;
    }
    w.check(SetLinearSolver(mem, linear_solver.get(), matrix.get()),
            (solver + "SetLinearSolver").c_str());
    if (jacobian == JacobianKind::sparse) {
      w.check(SetLinSysFn(mem, LinearSystemFn), (solver + "SetLinSysFn").c_str());
    } else if (jacobian != JacobianKind::none) {
      w.check(SetJacFn(mem, jacobian_fn), (solver + "SetJacFn").c_str());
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

  /// The run's Jacobian evaluations: linear_system's own count with KLU (the solver counts
  /// only the Jacobians it asked for itself), else the solver's.
  long jacobians(long counted_by_solver) const {
    return jacobian == JacobianKind::sparse ? jacobian_evaluations : counted_by_solver;
  }

  static int jacobian_fn(double t, N_Vector y, N_Vector, SUNMatrix jac, void* user, N_Vector,
                         N_Vector, N_Vector) {
    auto* w = static_cast<Workspace*>(user);
    try {
      const NewtonSystem& self = *w->newton;
      const std::size_t n = w->size;
      std::span<const double> ys{N_VGetArrayPointer(y), n};
      const auto ni = static_cast<Eigen::Index>(n);
      Eigen::Map<Eigen::MatrixXd> J(SM_DATA_D(jac), ni, ni);
      switch (self.jacobian) {
        case JacobianKind::dense_analytic:
          w->model->dense_jacobian(t, ys, J);
          break;
        case JacobianKind::dense_from_sparse: {
          std::vector<double>& values = w->newton->sparse_values;
          w->model->sparse_jacobian(t, ys, values);
          J.setZero();
          const auto& p = *self.pattern;
          for (std::size_t c = 0; c < n; ++c) {
            for (auto k = p.col_start[c]; k < p.col_start[c + 1]; ++k) {
              J(p.row_index[static_cast<std::size_t>(k)], static_cast<Eigen::Index>(c)) =
                  values[static_cast<std::size_t>(k)];
            }
          }
          break;
        }
        case JacobianKind::sparse:  // linear_system
        case JacobianKind::none:
          return -1;
      }
      return 0;
    } catch (const std::exception& e) {
      w->callback_error = e.what();
      return -1;
    }
  }

  /// KLU's Newton matrix M = I - gamma J (sparse_newton.hpp), written into the matrix's fixed
  /// pattern (set by write_pattern()), J evaluated when CVODE does not let the last one be
  /// reused (jok false).
  static int linear_system(double t, N_Vector y, N_Vector, SUNMatrix matrix, sunbooleantype jok,
                           sunbooleantype* jcur, double gamma, void* user, N_Vector, N_Vector,
                           N_Vector) {
    auto* w = static_cast<Workspace*>(user);
    try {
      NewtonSystem& self = *w->newton;
      if (!jok) {
        w->model->sparse_jacobian(t, {N_VGetArrayPointer(y), w->size}, self.sparse_values);
        ++self.jacobian_evaluations;
      }
      *jcur = jok ? SUNFALSE : SUNTRUE;
      self.solver_pattern.newton_matrix(self.sparse_values, gamma, SM_DATA_S(matrix));
      return 0;
    } catch (const std::exception& e) {
      w->callback_error = e.what();
      return -1;
    }
  }

  /// ARKStep's linear system function has the mass matrix as an extra argument (the identity
  /// here): the same Newton matrix M = I - gamma J as CVODE's.
  static int dirk_linear_system(double t, N_Vector y, N_Vector fy, SUNMatrix matrix, SUNMatrix,
                                sunbooleantype jok, sunbooleantype* jcur, double gamma, void* user,
                                N_Vector tmp1, N_Vector tmp2, N_Vector tmp3) {
    return linear_system(t, y, fy, matrix, jok, jcur, gamma, user, tmp1, tmp2, tmp3);
  }
};

// ---- the backends --------------------------------------------------------------------------
/// How an advance ended.
enum class Reached {
  output,       ///< tout
  event,        ///< an event function's root before tout
  step_budget,  ///< the per-call step limit (the study's max_steps)
  failure,      ///< a solver or model failure: the text is in the workspace
};

/// A SUNDIALS return flag as a Reached (ARKODE's flags have CVODE's values).
Reached reached(int flag) {
  static_assert(ARK_SUCCESS == CV_SUCCESS && ARK_TSTOP_RETURN == CV_TSTOP_RETURN &&
                ARK_ROOT_RETURN == CV_ROOT_RETURN && ARK_TOO_MUCH_WORK == CV_TOO_MUCH_WORK);
  if (flag == CV_ROOT_RETURN) return Reached::event;
  if (flag == CV_TOO_MUCH_WORK) return Reached::step_budget;
  return flag < 0 ? Reached::failure : Reached::output;
}

/// How and why a run ends early.
struct Stop {
  JobStatus status;
  std::string message;
};

/// One integration method: its solver memory, built for a run and reinitialised for the next
/// one of the same shape, and the same operations for each. The Integrator chooses one per
/// job by the run's method and keeps it while the method stays.
class Backend {
 public:
  virtual ~Backend() = default;
  /// Starts a run of the workspace's model (its size, event count and y(0) set there), with
  /// the event functions' directions: reinitialises the solver when the run's shape is the
  /// one it was built for, rebuilds it otherwise; stops at t_end.
  virtual void start(std::span<const int> directions) = 0;
  /// Advances to tout or to the first event before it: the workspace's state holds the state
  /// at the time reached, t that time.
  virtual Reached advance(double tout, double& t) = 0;
  virtual long steps() const = 0;
  /// After Reached::event: +1 / -1 for each event function that rose / fell through zero.
  virtual void roots_found(std::span<int> found) const = 0;
  /// Starts the run again from time t at the workspace's state, with its counters at zero;
  /// false where the method needs no restart.
  virtual bool restart(double t, std::span<const int> directions) = 0;
  virtual SolverStats statistics() const = 0;
};

/// CVODE: BDF with Newton's method on the Newton system, or Adams with fixed-point iteration.
class Cvode final : public Backend {
 public:
  Cvode(Workspace& w, bool adams) : w_(w), adams_(adams) {
    if (!adams_) w_.newton = &newton_.emplace();
  }
  ~Cvode() override { w_.newton = nullptr; }
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  void start(std::span<const int> directions) override {
    const Shape shape = newton_ ? newton_->choose(*w_.model, w_.size, w_.settings)
                                : Shape{w_.size, JacobianKind::none, 0};
    if (shape == built_) {
      w_.check(CVodeReInit(mem_.get(), 0.0, w_.state.get()), "CVodeReInit");
    } else {
      build(shape);
    }
    if (newton_) newton_->write_pattern();
    w_.arm<CVodeSetStopTime, CVodeRootInit, CVodeSetRootDirection>(mem_.get(), directions, "CVode");
  }

  Reached advance(double tout, double& t) override {
    return reached(CVode(mem_.get(), tout, w_.state.get(), &t, CV_NORMAL));
  }

  long steps() const override {
    long steps = 0;
    CVodeGetNumSteps(mem_.get(), &steps);
    return steps;
  }

  void roots_found(std::span<int> found) const override {
    CVodeGetRootInfo(mem_.get(), found.data());
  }

  bool restart(double t, std::span<const int> directions) override {
    w_.check(CVodeReInit(mem_.get(), t, w_.state.get()), "CVodeReInit");
    w_.check(CVodeSetNoInactiveRootWarn(mem_.get()), "CVodeSetNoInactiveRootWarn");
    w_.arm<CVodeSetStopTime, CVodeRootInit, CVodeSetRootDirection>(mem_.get(), directions, "CVode");
    return true;
  }

  SolverStats statistics() const override {
    SolverStats s;
    void* mem = mem_.get();
    CVodeGetNumSteps(mem, &s.steps);
    CVodeGetNumRhsEvals(mem, &s.rhs_evaluations);
    CVodeGetNumErrTestFails(mem, &s.error_test_failures);
    CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_failures);
    if (w_.roots) CVodeGetNumGEvals(mem, &s.root_evaluations);
    if (newton_) {
      long counted = 0;
      CVodeGetNumJacEvals(mem, &counted);
      s.jacobian_evaluations = newton_->jacobians(counted);
      CVodeGetNumLinSolvSetups(mem, &s.linear_setups);
    }
    return s;
  }

 private:
  void build(const Shape& shape) {
    built_ = {};
    mem_.reset();
    fixed_point_.reset();
    mem_.reset(CVodeCreate(adams_ ? CV_ADAMS : CV_BDF, w_.context.get()));
    if (!mem_) throw IntegrationError("CVodeCreate failed");
    void* mem = mem_.get();
    w_.check(CVodeSetErrHandlerFn(mem, Workspace::error_handler, &w_), "CVodeSetErrHandlerFn");
    use_norm(w_.state.get(), true);
    w_.check(CVodeInit(mem, Workspace::rhs, 0.0, w_.state.get()), "CVodeInit");
    w_.check(CVodeSetUserData(mem, &w_), "CVodeSetUserData");
    w_.check(CVodeSStolerances(mem, w_.settings.rtol, w_.settings.atol), "CVodeSStolerances");
    w_.check(CVodeSetMaxNumSteps(mem, w_.settings.max_steps), "CVodeSetMaxNumSteps");
    if (newton_) {
      newton_->attach<CVodeSetLinearSolver, CVodeSetLinSysFn, CVodeSetJacFn,
                      NewtonSystem::linear_system>(w_, mem, shape, "CVode");
    } else {
      fixed_point_.reset(SUNNonlinSol_FixedPoint(w_.state.get(), 0, w_.context.get()));
      if (!fixed_point_) throw IntegrationError("SUNNonlinSol_FixedPoint failed");
      w_.check(CVodeSetNonlinearSolver(mem, fixed_point_.get()), "CVodeSetNonlinearSolver");
    }
    built_ = shape;
  }

  Workspace& w_;
  bool adams_;
  Shape built_;
  // Destroyed in reverse order: the CVODE memory before the solvers it was given.
  std::optional<NewtonSystem> newton_;  ///< BDF only
  NonlinSolver fixed_point_;            ///< Adams only
  CvodeMemory mem_;
};

/// ARKODE's ERKStep with the Dormand-Prince 5(4) table.
class Erk final : public Backend {
 public:
  explicit Erk(Workspace& w) : w_(w) {}

  void start(std::span<const int> directions) override {
    const Shape shape{w_.size, JacobianKind::none, 0};
    if (shape == built_) {
      w_.check(ERKStepReInit(mem_.get(), Workspace::rhs, 0.0, w_.state.get()), "ERKStepReInit");
    } else {
      build(shape);
    }
    w_.arm<ERKStepSetStopTime, ERKStepRootInit, ERKStepSetRootDirection>(mem_.get(), directions,
                                                                         "ERKStep");
  }

  Reached advance(double tout, double& t) override {
    return reached(ERKStepEvolve(mem_.get(), tout, w_.state.get(), &t, ARK_NORMAL));
  }

  long steps() const override {
    long steps = 0;
    ERKStepGetNumSteps(mem_.get(), &steps);
    return steps;
  }

  void roots_found(std::span<int> found) const override {
    ERKStepGetRootInfo(mem_.get(), found.data());
  }

  bool restart(double t, std::span<const int> directions) override {
    w_.check(ERKStepReInit(mem_.get(), Workspace::rhs, t, w_.state.get()), "ERKStepReInit");
    w_.check(ERKStepSetNoInactiveRootWarn(mem_.get()), "ERKStepSetNoInactiveRootWarn");
    w_.arm<ERKStepSetStopTime, ERKStepRootInit, ERKStepSetRootDirection>(mem_.get(), directions,
                                                                         "ERKStep");
    return true;
  }

  SolverStats statistics() const override {
    SolverStats s;
    void* mem = mem_.get();
    ERKStepGetNumSteps(mem, &s.steps);
    ERKStepGetNumRhsEvals(mem, &s.rhs_evaluations);
    ERKStepGetNumErrTestFails(mem, &s.error_test_failures);
    // ARKODE's count of event evaluations is uninitialised memory after a RootInit with no
    // event functions: asked only when there are events.
    if (w_.roots) ERKStepGetNumGEvals(mem, &s.root_evaluations);
    return s;
  }

 private:
  void build(const Shape& shape) {
    built_ = {};
    mem_.reset();
    use_norm(w_.state.get(), false);
    mem_.reset(ERKStepCreate(Workspace::rhs, 0.0, w_.state.get(), w_.context.get()));
    if (!mem_) throw IntegrationError("ERKStepCreate failed");
    void* mem = mem_.get();
    w_.check(ERKStepSetErrHandlerFn(mem, Workspace::error_handler, &w_), "ERKStepSetErrHandlerFn");
    w_.check(ERKStepSetUserData(mem, &w_), "ERKStepSetUserData");
    w_.check(ERKStepSStolerances(mem, w_.settings.rtol, w_.settings.atol), "ERKStepSStolerances");
    w_.check(ERKStepSetMaxNumSteps(mem, w_.settings.max_steps), "ERKStepSetMaxNumSteps");
    w_.check(ERKStepSetTableNum(mem, ARKODE_DORMAND_PRINCE_7_4_5), "ERKStepSetTableNum");
    built_ = shape;
  }

  Workspace& w_;
  Shape built_;
  ErkMemory mem_;
};

/// ARKODE's ARKStep with the diagonally implicit table ARK4(3)6L[2]SA only, Newton's method on
/// the Newton system.
class Dirk final : public Backend {
 public:
  explicit Dirk(Workspace& w) : w_(w) { w_.newton = &newton_; }
  ~Dirk() override { w_.newton = nullptr; }
  Dirk(const Dirk&) = delete;
  Dirk& operator=(const Dirk&) = delete;

  void start(std::span<const int> directions) override {
    const Shape shape = newton_.choose(*w_.model, w_.size, w_.settings);
    if (shape == built_) {
      w_.check(ARKStepReInit(mem_.get(), nullptr, Workspace::rhs, 0.0, w_.state.get()),
               "ARKStepReInit");
    } else {
      build(shape);
    }
    newton_.write_pattern();
    w_.arm<ARKStepSetStopTime, ARKStepRootInit, ARKStepSetRootDirection>(mem_.get(), directions,
                                                                         "ARKStep");
  }

  Reached advance(double tout, double& t) override {
    return reached(ARKStepEvolve(mem_.get(), tout, w_.state.get(), &t, ARK_NORMAL));
  }

  long steps() const override {
    long steps = 0;
    ARKStepGetNumSteps(mem_.get(), &steps);
    return steps;
  }

  void roots_found(std::span<int> found) const override {
    ARKStepGetRootInfo(mem_.get(), found.data());
  }

  bool restart(double t, std::span<const int> directions) override {
    w_.check(ARKStepReInit(mem_.get(), nullptr, Workspace::rhs, t, w_.state.get()),
             "ARKStepReInit");
    w_.check(ARKStepSetNoInactiveRootWarn(mem_.get()), "ARKStepSetNoInactiveRootWarn");
    w_.arm<ARKStepSetStopTime, ARKStepRootInit, ARKStepSetRootDirection>(mem_.get(), directions,
                                                                         "ARKStep");
    return true;
  }

  SolverStats statistics() const override {
    SolverStats s;
    void* mem = mem_.get();
    long explicit_evals = 0;
    long counted = 0;
    ARKStepGetNumSteps(mem, &s.steps);
    ARKStepGetNumRhsEvals(mem, &explicit_evals, &s.rhs_evaluations);
    ARKStepGetNumErrTestFails(mem, &s.error_test_failures);
    ARKStepGetNumNonlinSolvConvFails(mem, &s.nonlinear_failures);
    if (w_.roots) ARKStepGetNumGEvals(mem, &s.root_evaluations);  // as ERKStep's
    ARKStepGetNumLinSolvSetups(mem, &s.linear_setups);
    ARKStepGetNumJacEvals(mem, &counted);
    s.jacobian_evaluations = newton_.jacobians(counted);
    return s;
  }

 private:
  void build(const Shape& shape) {
    built_ = {};
    mem_.reset();
    use_norm(w_.state.get(), true);
    mem_.reset(ARKStepCreate(nullptr, Workspace::rhs, 0.0, w_.state.get(), w_.context.get()));
    if (!mem_) throw IntegrationError("ARKStepCreate failed");
    void* mem = mem_.get();
    w_.check(ARKStepSetErrHandlerFn(mem, Workspace::error_handler, &w_), "ARKStepSetErrHandlerFn");
    w_.check(ARKStepSetUserData(mem, &w_), "ARKStepSetUserData");
    w_.check(ARKStepSStolerances(mem, w_.settings.rtol, w_.settings.atol), "ARKStepSStolerances");
    w_.check(ARKStepSetMaxNumSteps(mem, w_.settings.max_steps), "ARKStepSetMaxNumSteps");
    w_.check(ARKStepSetTableNum(mem, ARKODE_ARK436L2SA_DIRK_6_3_4, ARKODE_ERK_NONE),
             "ARKStepSetTableNum");
    newton_.attach<ARKStepSetLinearSolver, ARKStepSetLinSysFn, ARKStepSetJacFn,
                   NewtonSystem::dirk_linear_system>(w_, mem, shape, "ARKStep");
    built_ = shape;
  }

  Workspace& w_;
  Shape built_;
  // Destroyed in reverse order: the ARKStep memory before the solvers it was given.
  NewtonSystem newton_;
  ArkMemory mem_;
};

/// Boost.Odeint's Dormand-Prince 5(4) (odeint_stepper.hpp), on a fixed-size state up to
/// kOdeintFixedSizeMax unknowns.
class Odeint final : public Backend {
 public:
  explicit Odeint(Workspace& w) : w_(w) {}

  void start(std::span<const int> directions) override {
    if (!stepper_ || stepper_->size() != w_.size) {
      stepper_ = detail::make_odeint_dopri5(w_.size, w_.settings);
    }
    stepper_->start(*w_.model, w_.y(), w_.roots, directions);
  }

  Reached advance(double tout, double& t) override {
    try {
      switch (stepper_->advance(tout, w_.y(), t)) {
        case detail::OdeintStepper::Reached::output:
          return Reached::output;
        case detail::OdeintStepper::Reached::event:
          return Reached::event;
        case detail::OdeintStepper::Reached::step_budget:
          return Reached::step_budget;
      }
    } catch (const IntegrationError& e) {
      w_.solver_message = e.what();
    } catch (const std::exception& e) {
      w_.callback_error = e.what();
    }
    return Reached::failure;
  }

  long steps() const override { return stepper_->steps(); }
  void roots_found(std::span<int> found) const override { stepper_->events_found(found); }
  /// Odeint's own event location steps on from an exact zero of an event function.
  bool restart(double, std::span<const int>) override { return false; }

  SolverStats statistics() const override {
    SolverStats s;
    s.steps = stepper_->steps();
    s.rhs_evaluations = stepper_->rhs_evaluations();
    s.root_evaluations = stepper_->event_evaluations();
    return s;
  }

 private:
  Workspace& w_;
  std::unique_ptr<detail::OdeintStepper> stepper_;
};

std::unique_ptr<Backend> make_backend(Method method, Workspace& w) {
  switch (method) {
    case Method::cvode_bdf:
      return std::make_unique<Cvode>(w, false);
    case Method::cvode_adams:
      return std::make_unique<Cvode>(w, true);
    case Method::arkode_erk:
      return std::make_unique<Erk>(w);
    case Method::arkode_dirk:
      return std::make_unique<Dirk>(w);
    case Method::odeint_dopri5:
      return std::make_unique<Odeint>(w);
    case Method::automatic:
      break;
  }
  throw IntegrationError("no backend for method auto: it is resolved before (resolve_method)");
}

}  // namespace

struct Integrator::Impl {
  explicit Impl(const IntegratorSettings& s) : work(s) {}

  Workspace work;
  Method method = Method::automatic;  ///< the backend's; automatic: none chosen yet
  std::unique_ptr<Backend> backend;   ///< declared after the workspace: destroyed before it
  Integrator::AbandonCheck abandon = nullptr;
  std::vector<int> directions;  ///< the run's event directions
  SolverStats restarted;        ///< the run's counters before the backend's last restart

  /// The backend of a run's method: the one there while the method stays, else a new one
  /// (the old one destroyed first: it owns the workspace's Newton system pointer).
  Backend& backend_for(Method run_method) {
    if (!backend || run_method != method) {
      backend.reset();
      backend = make_backend(run_method, work);
      method = run_method;
    }
    return *backend;
  }

  /// Sets a run of `model` (n > 0 unknowns) up: the state vector holds y(0) and the backend
  /// of the run's method is started. False when y(0) is not finite.
  bool start(const Model& model, const ModelInfo& info, std::size_t n) {
    work.size_state(n);
    work.size = n;
    work.roots = info.events.size();
    model.initial_state(work.y());
    if (!all_finite(work.y())) return false;
    directions.clear();
    for (const auto& e : info.events) directions.push_back(e.direction);
    restarted = {};
    backend_for(resolve_method(work.settings.method, n, info.stiff)).start(directions);
    return true;
  }

  /// Restarts the backend at time t where an event function stays exactly zero after its
  /// event, as at a grazing contact: CVODE and ARKODE refuse to step on from there ("Root
  /// found at and very near t": the function is zero again within their root tolerance),
  /// but set such a function aside for their first step from a (re)start. False where the
  /// backend does not restart.
  bool restart_at_event(double t) {
    const SolverStats before = backend->statistics();
    if (!backend->restart(t, directions)) return false;
    add_solver_stats(restarted, before);
    work.solver_message.clear();
    return true;
  }

  /// The run's counters, over its restarts.
  SolverStats statistics() const {
    SolverStats s = backend->statistics();
    add_solver_stats(s, restarted);
    return s;
  }

  /// Why the run ends after an advance to t, if it does: a model or solver failure, the step
  /// budget, a non-finite state or a stop request (in this order).
  std::optional<Stop> stop(Reached reached, double t) const {
    auto at = [t] { return "t = " + std::to_string(t) + " s"; };
    auto budget = [&] {
      const std::string limit = std::to_string(work.settings.max_steps);
      return Stop{JobStatus::too_many_steps,
                  "max_steps (" + limit + ") reached at " + at() + "; raise integrator.max_steps"};
    };
    if (reached == Reached::failure || reached == Reached::step_budget) {
      if (!work.callback_error.empty()) return Stop{JobStatus::model_failure, work.callback_error};
      if (reached == Reached::step_budget) return budget();
      return Stop{JobStatus::solver_failure,
                  "integration failed at " + at() + ": " + work.solver_message};
    }
    if (!all_finite(work.y())) {
      return Stop{JobStatus::non_finite, "state became non-finite at " + at()};
    }
    if (restarted.steps + backend->steps() > work.settings.max_steps) return budget();
    if (abandon && abandon()) {
      return Stop{JobStatus::interrupted, "abandoned at " + at() + " on a stop request"};
    }
    return std::nullopt;
  }
};

Integrator::Integrator(const IntegratorSettings& settings)
    : impl_(std::make_unique<Impl>(settings)) {}
Integrator::~Integrator() = default;
const IntegratorSettings& Integrator::settings() const { return impl_->work.settings; }
void Integrator::set_abandon_check(AbandonCheck check) { impl_->abandon = check; }

RunResult Integrator::run(const Model& model, const ModelInfo& info, bool record_series) {
  Impl& d = *impl_;
  Workspace& w = d.work;
  const IntegratorSettings& s = w.settings;
  RunResult result;
  result.observables.assign(info.observables.size(), std::numeric_limits<double>::quiet_NaN());
  w.model = &model;
  w.callback_error.clear();
  w.solver_message.clear();
  const double linear_solver_seconds_before = linear_solver_seconds;
  bool integrating = false;  // the backend holds this run's statistics

  // A failed run keeps the work it did (steps, evaluations), which says how it failed.
  auto fail = [&](JobStatus status, std::string message, double t) {
    result.status = status;
    result.message = std::move(message);
    result.t_final = t;
    if (integrating) {
      result.stats = d.statistics();
      result.stats.linear_solver_seconds = linear_solver_seconds - linear_solver_seconds_before;
    }
    std::fill(result.observables.begin(), result.observables.end(),
              std::numeric_limits<double>::quiet_NaN());
    return result;
  };

  std::unique_ptr<Observer> observer;
  try {
    const std::size_t n = model.state_size();
    if (n == 0) {  // a closed-form model (theory curves): evaluated, not integrated
      model.observer()->finish(result.observables);
      result.status = JobStatus::ok;
      return result;
    }
    if (!d.start(model, info, n)) {
      return fail(JobStatus::non_finite, "initial state is not finite", 0.0);
    }
    observer = model.observer();
  } catch (const IntegrationError& e) {
    return fail(JobStatus::solver_failure, e.what(), 0.0);
  } catch (const std::exception& e) {
    return fail(JobStatus::model_failure, e.what(), 0.0);
  }

  Backend& backend = *d.backend;
  integrating = true;
  const std::span<const double> y = w.y();
  std::size_t series_width = 0;
  for (const auto& q : info.series) series_width += q.width;
  std::vector<double> series_row(series_width);
  std::vector<int> found(info.events.size());
  long sample_k = 0;
  long record_k = 0;
  const bool recording = record_series && series_width > 0;
  double t = 0.0;
  bool at_event = false;  // t is the time of the last advance's event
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
      const double next_record =
          recording ? std::min(static_cast<double>(record_k) * s.record_dt, s.t_end) : kInfinity;
      const double tout = std::min(next_sample, next_record);
      Reached reached = backend.advance(tout, t);
      if (reached == Reached::failure && at_event && w.callback_error.empty() &&
          d.restart_at_event(t)) {
        reached = backend.advance(tout, t);
      }
      at_event = reached == Reached::event;
      if (std::optional<Stop> stop = d.stop(reached, t)) {
        return fail(stop->status, std::move(stop->message), t);
      }
      if (reached == Reached::event) {
        backend.roots_found(found);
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
