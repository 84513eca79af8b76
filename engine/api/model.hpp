// The seam between the engine and the physics: what a model declares and what it computes.
//
// A model is a plain C++ class in studies/. It holds its parameters and its equations, and
// nothing else: it never sees YAML, HDF5, NLopt, threads or the command line. The engine
// (integrators, scheduler, store, searches) drives it only through this interface:
//
//     y' = rhs(t, y),  y(0) = initial_state,                 t in [0, t_end]
//     J  = d rhs / d y  (optional; dense or sparse with a fixed pattern)
//     g_k(t, y) = 0     (optional events; terminal ones end the run)
//
// Observables are computed online by an Observer the model hands out for each run: it sees
// the state at every sample time and at every event and reduces it to scalars, so no
// trajectory is stored unless a study asks for recorded series.
#pragma once

#include <Eigen/Dense>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace oddsweep {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();
/// The value of an observable that is undefined for a run (the model's doc says when).
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One entry of a model's parameter table: the single source of `oddsweep models`, the
/// documentation, the validation of studies and the attributes of a results file.
struct ParameterSpec {
  std::string name;            ///< identifier used in study files, e.g. "kappa_a"
  double default_value = 0.0;  ///< value used when a study does not set it
  std::string unit;            ///< SI unit, "1" for dimensionless, e.g. "N m/rad"
  double lower = -kInfinity;   ///< lower bound, inclusive unless lower_open
  double upper = kInfinity;    ///< upper bound, inclusive unless upper_open
  std::string doc;             ///< one-line meaning
  bool integer = false;        ///< value must be an integer (counts, sizes, indices)
  bool lower_open = false;     ///< the lower bound itself is excluded (e.g. a positive mass)
  bool upper_open = false;     ///< the upper bound itself is excluded
  /// Short label of plots and tables (a results file's long_name), at most kMaxLabelLength
  /// characters; empty: the doc is short enough to be its own label.
  std::string label = {};
};

/// The longest label (a results file's long_name) a plot axis shows whole.
inline constexpr std::size_t kMaxLabelLength = 40;

/// The short label of a parameter, observable or series: its label, or its doc when the
/// table gives none.
template <class Spec>
const std::string& label_of(const Spec& spec) {
  return spec.label.empty() ? spec.doc : spec.label;
}

/// The bounds as an interval, each end as it is: "(0, inf)", "[1, 64]", "[0, 1)". An
/// infinite end is always open.
std::string bounds_text(const ParameterSpec& spec);
/// Whether `value` lies within the bounds, honouring open ends (finiteness and integers are
/// checked elsewhere).
bool within_bounds(const ParameterSpec& spec, double value);

/// A scalar observable (one value per job) or a recorded time series (`width` columns per
/// sample).
struct QuantitySpec {
  QuantitySpec() = default;
  /// A model lists its series as {name, unit, doc, width, columns, label}, the last ones
  /// left out where they do not apply.
  QuantitySpec(std::string name_, std::string unit_, std::string doc_, std::size_t width_ = 1,
               std::vector<std::string> columns_ = {}, std::string label_ = {})
      : name(std::move(name_)),
        unit(std::move(unit_)),
        doc(std::move(doc_)),
        width(width_),
        columns(std::move(columns_)),
        label(std::move(label_)) {}

  std::string name;
  std::string unit;
  std::string doc;
  std::size_t width = 1;  ///< columns per sample; only meaningful for series
  /// Names of a series' columns (e.g. S1, S2), `width` of them, or none: numbered 0..width-1.
  std::vector<std::string> columns;
  std::string label;  ///< as ParameterSpec::label
};

/// A root function g(t, y) = 0 the integrator locates to its own tolerance.
struct EventSpec {
  std::string name;
  int direction = 0;      ///< +1: only g rising through 0, -1: only falling, 0: both
  bool terminal = false;  ///< the run ends at this event
  std::string doc;
};

enum class Method {
  cvode_bdf,    ///< CVODE, variable-order BDF with Newton iteration (stiff)
  cvode_adams,  ///< CVODE, Adams-Moulton with fixed-point iteration (non-stiff, smooth)
  arkode_erk,   ///< ARKODE ERKStep, Dormand-Prince 5(4) (non-stiff)
  /// ARKODE ARKStep, the diagonally implicit ARK4(3)6L[2]SA (order 4, 5 implicit stages) with
  /// Newton iteration and the same linear solvers as cvode_bdf (stiff and damped; slower than
  /// BDF on the lattices: bench/README.md, "ARKODE's implicit Runge-Kutta methods against
  /// BDF"; on an undamped oscillation its error is hundreds of times rtol)
  arkode_dirk,
  odeint_dopri5,  ///< Boost.Odeint Dormand-Prince 5(4), fixed-size state (small non-stiff)
  /// Chosen per run from the model's stiffness (ModelInfo::stiff) and state size: stiff:
  /// cvode_bdf; non-stiff up to 8 unknowns: odeint_dopri5; larger: arkode_erk.
  automatic,
};

enum class LinearSolver {
  automatic,  ///< sparse (KLU) when the model has a sparse Jacobian and n >= 16, else dense
  dense,
  sparse,
};

/// How a run is integrated and sampled. Each model declares defaults; a study may override
/// any field.
struct IntegratorSettings {
  Method method = Method::cvode_bdf;
  LinearSolver linear_solver = LinearSolver::automatic;
  double rtol = 1e-8;        ///< relative tolerance
  double atol = 1e-10;       ///< absolute tolerance (same for every component)
  double t_end = 10.0;       ///< end of the run, s (terminal events may end it earlier)
  long max_steps = 1000000;  ///< total internal steps allowed for one run
  double sample_dt = 0.01;   ///< observers see the state at t = k sample_dt, s
  double record_dt = 0.01;   ///< recorded series are written at t = k record_dt, s
};

/// Compressed-sparse-column pattern of a Jacobian (the layout of SUNDIALS' CSC matrices):
/// the non-zeros of column c are rows row_index[col_start[c] .. col_start[c+1]).
struct SparsityPattern {
  std::size_t size = 0;                 ///< n: the matrix is n x n
  std::vector<std::int64_t> col_start;  ///< n + 1 entries
  std::vector<std::int64_t> row_index;  ///< nnz entries, sorted within each column
  std::size_t nonzeros() const { return row_index.size(); }
};

/// The Jacobian at a rest state, for linear stability. The engine computes its eigenvalues.
struct Linearisation {
  Eigen::MatrixXd jacobian;  ///< d rhs / d y at the rest state (n x n)
  /// Columns span exact zero modes to exclude (rigid-body translations, rotations): an
  /// eigenvalue whose eigenvector lies in their span is not a deformation mode.
  Eigen::MatrixXd zero_modes;
  /// Rows are linear functionals of the state that define the modes of interest (e.g. the
  /// hinge angles of a lattice). A mode counts only when its normalised projection on them
  /// exceeds `min_projection`. Empty: every mode counts.
  Eigen::MatrixXd observed;
  double min_projection = 0.0;
  /// The equilibrium of this model's rhs() at which `jacobian` was taken, when it is one (the
  /// first Lyapunov coefficient of a Hopf point differentiates rhs() there); empty when the
  /// Jacobian is not that of rhs() at a state (a closed form, or another model's rest).
  Eigen::VectorXd rest_state;
  /// Quantities the motion conserves exactly (the angular momentum of a free body), by their
  /// gradients (row k) and Hessians at rest_state. A cycle keeps their rest values, which fixes
  /// its mean drift along the zero modes (a free body turns against its deformation wave) and
  /// so the first Lyapunov coefficient; none declared: that drift is taken to be zero.
  Eigen::MatrixXd conserved_gradients;
  std::vector<Eigen::MatrixXd> conserved_hessians;
};

/// Online reduction of one run to the model's scalar observables.
class Observer {
 public:
  virtual ~Observer() = default;
  /// The state at sample time t (t = 0, sample_dt, 2 sample_dt, ..., and t_end).
  /// Return false to end the run early: the observation window is over.
  virtual bool sample(double t, std::span<const double> y) = 0;
  /// An event located by the integrator (index into the model's event table).
  virtual void event(std::size_t /*which*/, double /*t*/, std::span<const double> /*y*/) {}
  /// Writes the observables in the order of the model's observable table; NaN where a value
  /// is undefined for this run.
  virtual void finish(std::span<double> values) = 0;
};

/// The values a model is built from, in the order of its parameter table.
class ParameterValues {
 public:
  ParameterValues(const std::vector<ParameterSpec>& specs, std::vector<double> values);
  /// The value of a named parameter; throws ModelError for a name not in the table.
  double operator()(std::string_view name) const;
  std::span<const double> values() const { return values_; }
  const std::vector<ParameterSpec>& specs() const { return *specs_; }

 private:
  const std::vector<ParameterSpec>* specs_;
  std::vector<double> values_;
};

/// Throws ModelError naming the first value outside its parameter's bounds, or not an integer
/// where the table declares one. The engine refuses such a study with its file:line:col before
/// any work; this refuses the same values for a model built directly (tests, tools): every
/// registered factory and every ParameterTable::read make this check.
void require_within_bounds(const ParameterValues& values);

/// One configured instance of a model: parameters fixed, equations ready. Cheap to build;
/// the engine makes one per job. All methods are const and thread-compatible.
class Model {
 public:
  virtual ~Model() = default;

  /// Size of y. A model of size 0 has no dynamics (a closed-form theory curve): the engine
  /// skips integration and calls its observer's finish() directly.
  virtual std::size_t state_size() const = 0;
  virtual void initial_state(std::span<double> y) const = 0;
  virtual void rhs(double t, std::span<const double> y, std::span<double> dydt) const = 0;

  /// Dense Jacobian, column-major n x n, when has_dense_jacobian(). Otherwise the integrator
  /// uses difference quotients.
  virtual bool has_dense_jacobian() const { return false; }
  virtual void dense_jacobian(double t, std::span<const double> y,
                              Eigen::Ref<Eigen::MatrixXd> jac) const;

  /// Sparse Jacobian: the pattern is fixed for the model instance; values in pattern order.
  virtual std::optional<SparsityPattern> sparsity() const { return std::nullopt; }
  virtual void sparse_jacobian(double t, std::span<const double> y, std::span<double> values) const;

  /// How many of the last unknowns are quadratures: integrals of the motion (work, time
  /// averages) that nothing depends on. Their rows of the Jacobian may be left zero: the
  /// Newton matrix is then exact on the motion, whose update fixes theirs.
  virtual std::size_t quadratures() const { return 0; }

  /// Event functions g_k, in the order of the model's event table.
  virtual void events(double t, std::span<const double> y, std::span<double> g) const;

  /// Recorded series at time t, all series of the model's series table concatenated.
  virtual void series(double t, std::span<const double> y, std::span<double> values) const;

  /// A fresh observer for one run.
  virtual std::unique_ptr<Observer> observer() const = 0;

  /// Linearisation at the rest state, for the growth-rate criterion; nullopt if the model
  /// has no rest state.
  virtual std::optional<Linearisation> linearisation() const { return std::nullopt; }

  /// The continuous symmetry `which` of the model's symmetry table (ModelInfo::symmetries)
  /// applied to y: out = g(s) y, a one-parameter group (g(0) = identity) that maps solutions
  /// to solutions (rhs(g y) = Dg rhs(y)). A relative periodic orbit closes up to these
  /// (engine/orbit/orbit.hpp). Throws ModelError for a model without symmetries.
  virtual void apply_symmetry(std::size_t which, double s, std::span<const double> y,
                              std::span<double> out) const;

  /// The model's discrete symmetry g (ModelInfo::discrete_symmetry) applied `power` times to
  /// y: out = g^power y, any integer power (g^0 = identity, g^-1 its inverse). It maps solutions
  /// to solutions and commutes with the continuous symmetries: a wheel rolled by one face on a
  /// straight profile is itself relabelled by one vertex (and translated, which is the
  /// continuous part). A relative periodic orbit of k rolls closes on g^k (engine/orbit/
  /// orbit.hpp). Throws ModelError for a model without one.
  virtual void apply_discrete_symmetry(int power, std::span<const double> y,
                                       std::span<double> out) const;
};

}  // namespace oddsweep
