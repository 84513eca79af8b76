// The flow and its sensitivities by CVODES (flow.hpp has the equations).
#include "flow.hpp"

#include "error.hpp"
#include "sparse_newton.hpp"
#include "stop.hpp"
#include "sundials_handles.hpp"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace oddsweep {

namespace {

/// The sensitivity vectors, an array of `count` clones.
struct VectorArray {
  N_Vector* vectors = nullptr;
  int count = 0;
  VectorArray() = default;
  VectorArray(const VectorArray&) = delete;
  VectorArray& operator=(const VectorArray&) = delete;
  ~VectorArray() {
    if (vectors) N_VDestroyVectorArray(vectors, count);
  }
};

std::span<const double> view(N_Vector v) {
  return {N_VGetArrayPointer(v), static_cast<std::size_t>(N_VGetLength(v))};
}
std::span<double> span(N_Vector v) {
  return {N_VGetArrayPointer(v), static_cast<std::size_t>(N_VGetLength(v))};
}

}  // namespace

struct Flow::Impl {
  const Model& model;
  FlowSettings settings;
  std::size_t n, columns;
  sundials::Context context;
  sundials::Vector state;
  sundials::Matrix matrix;
  sundials::LinSolver solver;
  sundials::CvodeMemory mem;
  VectorArray sens;
  std::vector<double> abstol_sens;
  Eigen::MatrixXd jac;                  ///< the sensitivities' J, formed once per call
  mutable std::vector<double> values;   ///< a sparse Jacobian's values
  std::optional<SolverPattern> sparse;  ///< KLU's pattern (the integrator's rule); none: dense
  std::vector<double> newton_values;    ///< the model's J in its pattern, for KLU's matrix
  mutable std::vector<double> shifted, base;
  std::string callback_error, solver_message;
  std::size_t roots = 0;
  long steps_before = 0;
  bool abandoned = false;  ///< the right-hand side met a stop request whose grace is over

  Impl(const Model& m, const FlowSettings& s, std::size_t c)
      : model(m), settings(s), n(m.state_size()), columns(c) {
    if (n == 0) throw IntegrationError("a periodic orbit needs a model with a state");
    SUNContext ctx = nullptr;
    if (SUNContext_Create(nullptr, &ctx) != 0) throw IntegrationError("SUNContext_Create failed");
    context.reset(ctx);
    const auto size = static_cast<sunindextype>(n);
    state.reset(N_VNew_Serial(size, context.get()));
    // The sweep integrator's choice of linear solver (sparse_newton.hpp): KLU for a model with
    // a sparse Jacobian from kSparseFromSize unknowns on, SUNDIALS' dense LU below.
    if (const std::optional<SparsityPattern> pattern = m.sparsity();
        pattern && n >= kSparseFromSize) {
      sparse = with_diagonal(*pattern);
      newton_values.resize(pattern->nonzeros());
      const SparsityPattern& p = sparse->pattern;
      matrix.reset(SUNSparseMatrix(size, size, static_cast<sunindextype>(p.nonzeros()), CSC_MAT,
                                   context.get()));
      if (!matrix) throw IntegrationError("CVODES: out of memory");
      std::copy(p.col_start.begin(), p.col_start.end(), SM_INDEXPTRS_S(matrix.get()));
      std::copy(p.row_index.begin(), p.row_index.end(), SM_INDEXVALS_S(matrix.get()));
      solver.reset(SUNLinSol_KLU(state.get(), matrix.get(), context.get()));
      if (solver) {
        check(SUNLinSol_KLUSetOrdering(solver.get(), kKluOrdering), "SUNLinSol_KLUSetOrdering");
      }
    } else {
      matrix.reset(SUNDenseMatrix(size, size, context.get()));
      solver.reset(SUNLinSol_Dense(state.get(), matrix.get(), context.get()));
    }
    mem.reset(CVodeCreate(CV_BDF, context.get()));
    if (!state || !matrix || !solver || !mem) throw IntegrationError("CVODES: out of memory");
    N_VConst(0.0, state.get());
    check(CVodeSetErrHandlerFn(mem.get(), error_handler, this), "CVodeSetErrHandlerFn");
    check(CVodeInit(mem.get(), rhs, 0.0, state.get()), "CVodeInit");
    check(CVodeSetUserData(mem.get(), this), "CVodeSetUserData");
    check(CVodeSStolerances(mem.get(), s.rtol, s.atol), "CVodeSStolerances");
    check(CVodeSetMaxNumSteps(mem.get(), s.max_steps), "CVodeSetMaxNumSteps");
    check(CVodeSetLinearSolver(mem.get(), solver.get(), matrix.get()), "CVodeSetLinearSolver");
    if (sparse) {
      check(CVodeSetLinSysFn(mem.get(), linear_system), "CVodeSetLinSysFn");
    } else {
      check(CVodeSetJacFn(mem.get(), dense_jac), "CVodeSetJacFn");
    }
    jac.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    if (columns > 0) {
      sens.count = static_cast<int>(columns);
      sens.vectors = N_VCloneVectorArray(sens.count, state.get());
      if (!sens.vectors) throw IntegrationError("CVODES: out of memory");
      for (int k = 0; k < sens.count; ++k) N_VConst(0.0, sens.vectors[k]);
      check(CVodeSensInit(mem.get(), sens.count, CV_STAGGERED, sens_rhs, sens.vectors),
            "CVodeSensInit");
      abstol_sens.assign(columns, s.atol);
      check(CVodeSensSStolerances(mem.get(), s.rtol, abstol_sens.data()), "CVodeSensSStolerances");
      check(CVodeSetSensErrCon(mem.get(), s.sensitivities_in_error_test ? SUNTRUE : SUNFALSE),
            "CVodeSetSensErrCon");
    }
  }

  void check(int flag, const char* what) const {
    if (flag < 0) {
      throw IntegrationError(std::string(what) + " failed (flag " + std::to_string(flag) + ")" +
                             (solver_message.empty() ? "" : ": " + solver_message));
    }
  }

  static void error_handler(int, const char*, const char*, char* msg, void* data) {
    static_cast<Impl*>(data)->solver_message = msg;
  }

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* data) {
    auto* self = static_cast<Impl*>(data);
    // A shot of a slow model takes seconds or minutes: a stop request is met inside it, as the
    // sweep's integrator meets it (stop.hpp), not only between the solvers' iterations.
    if (abandon_due()) {
      self->abandoned = true;
      return -1;
    }
    try {
      self->model.rhs(t, view(y), span(ydot));
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
    for (double v : view(ydot)) {
      if (!std::isfinite(v)) return 1;  // recoverable: CVODES retries with a smaller step
    }
    return 0;
  }

  static int dense_jac(sunrealtype t, N_Vector y, N_Vector, SUNMatrix jac, void* data, N_Vector,
                       N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(data);
    try {
      const auto size = static_cast<Eigen::Index>(self->n);
      Eigen::Map<Eigen::MatrixXd> target(SUNDenseMatrix_Data(jac), size, size);
      self->jacobian(t, view(y), target);
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
    return 0;
  }

  /// KLU's Newton matrix M = I - gamma J in its fixed pattern, J evaluated where CVODES does not
  /// let the last one be reused (jok false).
  static int linear_system(sunrealtype t, N_Vector y, N_Vector, SUNMatrix matrix,
                           sunbooleantype jok, sunbooleantype* jcur, sunrealtype gamma, void* data,
                           N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(data);
    try {
      if (!jok) self->model.sparse_jacobian(t, view(y), self->newton_values);
      *jcur = jok ? SUNFALSE : SUNTRUE;
      self->sparse->newton_matrix(self->newton_values, gamma, SM_DATA_S(matrix));
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
    return 0;
  }

  /// ySdot_k = J(t, y) yS_k for every column: J formed once for all of them.
  static int sens_rhs(int count, sunrealtype t, N_Vector y, N_Vector, N_Vector* ys, N_Vector* ysdot,
                      void* data, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(data);
    try {
      self->jacobian(t, view(y), self->jac);
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
    const auto size = static_cast<Eigen::Index>(self->n);
    for (int k = 0; k < count; ++k) {
      Eigen::Map<const Eigen::VectorXd> in(N_VGetArrayPointer(ys[k]), size);
      Eigen::Map<Eigen::VectorXd> out(N_VGetArrayPointer(ysdot[k]), size);
      out.noalias() = self->jac * in;
    }
    return 0;
  }

  static int roots_of(sunrealtype t, N_Vector y, sunrealtype* g, void* data) {
    auto* self = static_cast<Impl*>(data);
    try {
      self->model.events(t, view(y), {g, self->roots});
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
    return 0;
  }

  void jacobian(double t, std::span<const double> x, Eigen::Ref<Eigen::MatrixXd> out) const {
    if (model.has_dense_jacobian()) {
      out.setZero();
      model.dense_jacobian(t, x, out);
      return;
    }
    if (const std::optional<SparsityPattern> pattern = model.sparsity()) {
      values.resize(pattern->nonzeros());
      model.sparse_jacobian(t, x, values);
      out.setZero();
      for (std::size_t c = 0; c < n; ++c) {
        for (auto k = pattern->col_start[c]; k < pattern->col_start[c + 1]; ++k) {
          out(pattern->row_index[static_cast<std::size_t>(k)], static_cast<Eigen::Index>(c)) =
              values[static_cast<std::size_t>(k)];
        }
      }
      return;
    }
    // Forward differences, the step sqrt(eps) max(|x_c|, 1).
    shifted.assign(x.begin(), x.end());
    base.resize(n);
    std::vector<double> moved(n);
    model.rhs(t, x, base);
    const double root_eps = std::sqrt(std::numeric_limits<double>::epsilon());
    for (std::size_t c = 0; c < n; ++c) {
      const double h = root_eps * std::max(std::abs(x[c]), 1.0);
      shifted[c] = x[c] + h;
      model.rhs(t, shifted, moved);
      shifted[c] = x[c];
      for (std::size_t r = 0; r < n; ++r) {
        out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = (moved[r] - base[r]) / h;
      }
    }
  }

  /// Restarts the solver at x0 for a run over [t0, t0 + T], with sensitivities when
  /// `with_sens`, started from the identity's columns or from `start`'s.
  void restart(std::span<const double> x0, double period, bool with_sens, std::size_t events,
               const Eigen::MatrixXd* start = nullptr, double t0 = 0) {
    if (!(period > 0) || !std::isfinite(period)) {
      throw IntegrationError("period " + std::to_string(period) + " is not positive");
    }
    long taken = 0;
    CVodeGetNumSteps(mem.get(), &taken);
    steps_before += taken;  // ReInit sets CVODES' count back to 0
    std::copy(x0.begin(), x0.end(), span(state.get()).begin());
    callback_error.clear();
    solver_message.clear();
    abandoned = false;
    check(CVodeReInit(mem.get(), t0, state.get()), "CVodeReInit");
    check(CVodeSetStopTime(mem.get(), t0 + period), "CVodeSetStopTime");
    if (columns > 0) {
      if (with_sens) {
        for (int k = 0; k < sens.count; ++k) {
          N_VConst(0.0, sens.vectors[k]);
          if (start == nullptr) {
            N_VGetArrayPointer(sens.vectors[k])[k] = 1.0;
          } else if (k < start->cols()) {
            Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(sens.vectors[k]),
                                        static_cast<Eigen::Index>(n)) = start->col(k);
          }
        }
        check(CVodeSensReInit(mem.get(), CV_STAGGERED, sens.vectors), "CVodeSensReInit");
      } else {
        check(CVodeSensToggleOff(mem.get()), "CVodeSensToggleOff");
      }
    }
    roots = events;
    check(CVodeRootInit(mem.get(), static_cast<int>(events), events > 0 ? roots_of : nullptr),
          "CVodeRootInit");
  }

  /// Advances to `tout`; returns the flag (CV_SUCCESS, CV_TSTOP_RETURN, CV_ROOT_RETURN).
  int advance(double tout, double& reached) {
    const int flag = CVode(mem.get(), tout, state.get(), &reached, CV_NORMAL);
    if (flag < 0 && abandoned) {
      throw Interrupted("integration abandoned at t = " + std::to_string(reached) +
                        " on a stop request");
    }
    if (flag < 0) {
      std::string why = !callback_error.empty() ? "the model failed: " + callback_error
                        : flag == CV_TOO_MUCH_WORK
                            ? "more than " + std::to_string(settings.max_steps) + " steps"
                            : "CVODES flag " + std::to_string(flag) +
                                  (solver_message.empty() ? "" : ": " + solver_message);
      throw IntegrationError("integration failed at t = " + std::to_string(reached) + ": " + why);
    }
    return flag;
  }
};

Flow::Flow(const Model& model, const FlowSettings& settings, std::size_t columns)
    : impl_(std::make_unique<Impl>(model, settings, columns)) {}
Flow::~Flow() = default;

void Flow::shoot(std::span<const double> x0, double period, Eigen::VectorXd& end,
                 Eigen::MatrixXd* sensitivities) {
  Impl& w = *impl_;
  const bool with_sens = sensitivities != nullptr && w.columns > 0;
  w.restart(x0, period, with_sens, 0);
  double t = 0;
  while (t < period) w.advance(period, t);
  end = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(w.state.get()),
                                          static_cast<Eigen::Index>(w.n));
  if (with_sens) {
    double at = 0;
    w.check(CVodeGetSens(w.mem.get(), &at, w.sens.vectors), "CVodeGetSens");
    sensitivities->resize(static_cast<Eigen::Index>(w.n), static_cast<Eigen::Index>(w.columns));
    for (int k = 0; k < w.sens.count; ++k) {
      sensitivities->col(k) = Eigen::Map<const Eigen::VectorXd>(
          N_VGetArrayPointer(w.sens.vectors[k]), static_cast<Eigen::Index>(w.n));
    }
  }
}

void Flow::sample(
    std::span<const double> x0, double period, std::span<const double> times,
    std::span<const int> events,
    const std::function<void(std::size_t, double, std::span<const double>)>& visit,
    const std::function<void(std::size_t, double, std::span<const double>)>& on_event) {
  Impl& w = *impl_;
  w.restart(x0, period, false, events.size());
  std::vector<int> directions(events.begin(), events.end());
  if (!directions.empty()) {
    w.check(CVodeSetRootDirection(w.mem.get(), directions.data()), "CVodeSetRootDirection");
  }
  std::vector<int> found(events.size());
  double t = 0;
  std::size_t k = 0;
  while (k < times.size() && times[k] <= 0) visit(k++, 0.0, x0);
  while (k < times.size()) {
    const double tout = std::min(times[k], period);
    const int flag = w.advance(tout, t);
    if (flag == CV_ROOT_RETURN) {
      w.check(CVodeGetRootInfo(w.mem.get(), found.data()), "CVodeGetRootInfo");
      for (std::size_t e = 0; e < found.size(); ++e) {
        if (found[e] != 0) on_event(e, t, view(w.state.get()));
      }
      continue;
    }
    visit(k++, t, view(w.state.get()));
  }
}

void Flow::carry(std::span<const double> x0, double t0, double period, const Eigen::MatrixXd& start,
                 std::span<const double> times,
                 const std::function<void(std::size_t, double, std::span<const double>)>& visit,
                 Eigen::VectorXd& end, Eigen::MatrixXd& tangents) {
  Impl& w = *impl_;
  w.restart(x0, period, w.columns > 0, 0, &start, t0);
  const double t_end = t0 + period;
  double t = t0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (times[k] <= t0) {
      visit(k, t0, x0);
      continue;
    }
    w.advance(std::min(times[k], t_end), t);
    visit(k, t, view(w.state.get()));
  }
  while (t < t_end) w.advance(t_end, t);
  end = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(w.state.get()),
                                          static_cast<Eigen::Index>(w.n));
  tangents.resize(static_cast<Eigen::Index>(w.n), static_cast<Eigen::Index>(w.columns));
  if (w.columns == 0) return;
  double at = 0;
  w.check(CVodeGetSens(w.mem.get(), &at, w.sens.vectors), "CVodeGetSens");
  for (int k = 0; k < w.sens.count; ++k) {
    tangents.col(k) = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(w.sens.vectors[k]),
                                                        static_cast<Eigen::Index>(w.n));
  }
}

void Flow::jacobian(double t, std::span<const double> x, Eigen::Ref<Eigen::MatrixXd> jac) const {
  impl_->jacobian(t, x, jac);
}

long Flow::steps() const {
  long steps = 0;
  CVodeGetNumSteps(impl_->mem.get(), &steps);
  return impl_->steps_before + steps;
}

}  // namespace oddsweep
