// The contract every registered model keeps with the engine (engine/api/model.hpp), checked
// over the registry, so that a new model is covered by its registration line alone:
//
//   - its analytic Jacobians (dense and sparse) agree with central differences of rhs() at a
//     generic state, and no non-zero difference lies outside the sparse pattern (rows of
//     declared quadratures aside, which may be left zero; nothing may depend on them);
//   - after a run at its defaults, finish() has written every observable, each finite or NaN
//     (the model's documented "undefined for this run");
//   - events() and series() write exactly the widths their tables declare, no more, no less;
//   - a parameter value outside its bounds, or a fraction where an integer is declared, is
//     refused with ModelError when the model is built;
//   - a model with contacts has the contact law's parameters as contact.hpp declares them:
//     the same names in the same order, units and bounds, only the defaults and notes its own.
//
// Models of state size 0 (closed forms) get the checks that apply: finish and the bounds.
#include "contact.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "model_run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <numeric>
#include <span>
#include <string>
#include <vector>

namespace {

using namespace oddsweep;
using studies::test_support::all_models;

/// A value no model computes: marks what a call left unwritten.
constexpr double kUnwritten = -1.2345678e300;
/// Extra entries past each declared width, which a call must leave alone.
constexpr std::size_t kGuard = 4;

const ModelRegistry& registry() {
  static const ModelRegistry models = all_models();
  return models;
}

const ModelInfo& info_of(const std::string& name) { return registry().find(name); }

std::unique_ptr<Model> at_defaults(const ModelInfo& info) {
  return info.create(ParameterValues(info.parameters, info.default_values()));
}

std::size_t series_width(const ModelInfo& info) {
  std::size_t width = 0;
  for (const auto& s : info.series) width += s.width;
  return width;
}

/// The model, with every call the engine makes checked against the declared widths: events
/// and series write exactly their table's widths, finish every observable.
class CheckedModel final : public Model {
 public:
  CheckedModel(const Model& inner, const ModelInfo& info) : inner_(inner), info_(info) {}

  std::size_t state_size() const override { return inner_.state_size(); }
  void initial_state(std::span<double> y) const override { inner_.initial_state(y); }
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override {
    inner_.rhs(t, y, dydt);
  }
  bool has_dense_jacobian() const override { return inner_.has_dense_jacobian(); }
  void dense_jacobian(double t, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override {
    inner_.dense_jacobian(t, y, jac);
  }
  std::optional<SparsityPattern> sparsity() const override { return inner_.sparsity(); }
  void sparse_jacobian(double t, std::span<const double> y,
                       std::span<double> values) const override {
    inner_.sparse_jacobian(t, y, values);
  }
  void events(double t, std::span<const double> y, std::span<double> g) const override {
    guarded(g, "events", [&](std::span<double> inner) { inner_.events(t, y, inner); });
  }
  void series(double t, std::span<const double> y, std::span<double> values) const override {
    guarded(values, "series", [&](std::span<double> inner) { inner_.series(t, y, inner); });
  }
  std::unique_ptr<Observer> observer() const override {
    return std::make_unique<CheckedObserver>(inner_.observer(), info_);
  }
  std::optional<Linearisation> linearisation() const override { return inner_.linearisation(); }
  std::size_t quadratures() const override { return inner_.quadratures(); }

 private:
  struct CheckedObserver final : Observer {
    CheckedObserver(std::unique_ptr<Observer> wrapped, const ModelInfo& model)
        : inner(std::move(wrapped)), info(model) {}
    bool sample(double t, std::span<const double> y) override { return inner->sample(t, y); }
    void event(std::size_t which, double t, std::span<const double> y) override {
      EXPECT_LT(which, info.events.size()) << info.name;
      inner->event(which, t, y);
    }
    void finish(std::span<double> values) override {
      std::vector<double> row(values.size(), kUnwritten);
      inner->finish(row);
      for (std::size_t k = 0; k < row.size(); ++k) {
        EXPECT_NE(row[k], kUnwritten) << info.name << ": finish() left observable '"
                                      << info.observables[k].name << "' unwritten";
      }
      std::copy(row.begin(), row.end(), values.begin());
    }
    std::unique_ptr<Observer> inner;
    const ModelInfo& info;
  };

  template <class Call>
  void guarded(std::span<double> out, const char* what, Call call) const {
    std::vector<double> buffer(out.size() + kGuard, kUnwritten);
    call(std::span<double>(buffer).first(out.size()));
    for (std::size_t k = 0; k < buffer.size(); ++k) {
      if (k < out.size()) {
        EXPECT_NE(buffer[k], kUnwritten) << info_.name << ": " << what << " left entry " << k
                                         << " of its declared " << out.size() << " unwritten";
      } else {
        EXPECT_EQ(buffer[k], kUnwritten)
            << info_.name << ": " << what << " wrote past its declared " << out.size();
      }
    }
    std::copy(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(out.size()),
              out.begin());
  }

  const Model& inner_;
  const ModelInfo& info_;
};

class Contract : public ::testing::TestWithParam<std::string> {};

std::string name_of(const ::testing::TestParamInfo<std::string>& param) { return param.param; }

INSTANTIATE_TEST_SUITE_P(EveryRegisteredModel, Contract, ::testing::ValuesIn(all_models().names()),
                         name_of);

// ---- parameters ------------------------------------------------------------------------------

/// Values just outside each finite bound (at an open bound: the bound itself) and a fraction
/// for each integer parameter: each alone must stop the model from being built.
TEST_P(Contract, OutOfBoundsParametersAreRefused) {
  const ModelInfo& info = info_of(GetParam());
  for (std::size_t i = 0; i < info.parameters.size(); ++i) {
    const ParameterSpec& spec = info.parameters[i];
    std::vector<double> bad;
    if (std::isfinite(spec.lower)) {
      bad.push_back(spec.lower_open ? spec.lower
                                    : spec.lower - std::max(1.0, std::abs(spec.lower)));
    }
    if (std::isfinite(spec.upper)) {
      bad.push_back(spec.upper_open ? spec.upper
                                    : spec.upper + std::max(1.0, std::abs(spec.upper)));
    }
    if (spec.integer) bad.push_back(spec.default_value + 0.5);
    for (const double value : bad) {
      std::vector<double> values = info.default_values();
      values[i] = value;
      EXPECT_THROW(info.create(ParameterValues(info.parameters, values)), ModelError)
          << info.name << ": " << spec.name << " = " << value << " outside " << bounds_text(spec);
    }
  }
}

TEST_P(Contract, ContactParametersAreTheContactLaws) {
  const ModelInfo& info = info_of(GetParam());
  const ParameterTable<studies::ContactLaw> law_table =
      studies::contact_law_table(studies::ContactLaw{}, studies::ContactNotes{});
  const std::vector<ParameterSpec>& law = law_table.specs();
  const auto first =
      std::find_if(info.parameters.begin(), info.parameters.end(), [&](const ParameterSpec& p) {
        return std::any_of(law.begin(), law.end(), [&](const auto& c) { return c.name == p.name; });
      });
  if (first == info.parameters.end()) return;  // a model without contacts
  ASSERT_GE(info.parameters.end() - first, static_cast<std::ptrdiff_t>(law.size())) << info.name;
  for (std::size_t k = 0; k < law.size(); ++k) {
    const ParameterSpec& spec = first[static_cast<std::ptrdiff_t>(k)];
    const std::string where = info.name + ": " + law[k].name;
    EXPECT_EQ(spec.name, law[k].name) << where;
    EXPECT_EQ(spec.unit, law[k].unit) << where;
    EXPECT_EQ(spec.lower, law[k].lower) << where;
    EXPECT_EQ(spec.upper, law[k].upper) << where;
    EXPECT_EQ(spec.lower_open, law[k].lower_open) << where;
    EXPECT_EQ(spec.upper_open, law[k].upper_open) << where;
    EXPECT_EQ(spec.integer, law[k].integer) << where;
    EXPECT_EQ(spec.doc.rfind(law[k].doc, 0), 0u) << where << ": the law's meaning first";
  }
}

TEST(ContactLawParameters, RefuseWhatTheLawCannotUse) {
  // validate(Environment) refuses eps <= 0, and tanh(v_t / v_s) needs v_s > 0: both bounds
  // are open at 0, so a study is refused before any work, not each of its jobs.
  const ParameterTable<studies::ContactLaw> table =
      studies::contact_law_table(studies::ContactLaw{}, studies::ContactNotes{});
  std::vector<std::string> open_at_zero;
  for (const ParameterSpec& spec : table.specs()) {
    EXPECT_EQ(spec.lower, 0.0) << spec.name;
    if (spec.lower_open) open_at_zero.push_back(spec.name);
  }
  EXPECT_EQ(open_at_zero, (std::vector<std::string>{"contact_smoothing", "slip_velocity"}));
}

TEST_P(Contract, DefaultsAreWithinBoundsAndBuild) {
  const ModelInfo& info = info_of(GetParam());
  for (const ParameterSpec& spec : info.parameters) {
    EXPECT_TRUE(within_bounds(spec, spec.default_value)) << info.name << ": " << spec.name;
    EXPECT_FALSE(spec.doc.empty()) << info.name << ": " << spec.name;
  }
  EXPECT_NO_THROW(at_defaults(info)) << info.name;
}

// ---- Jacobians -------------------------------------------------------------------------------

/// A generic state near the model's start: its initial state with every component moved by a
/// distinct small amount (1e-4 of the component's scale, at least 1e-6), so that no symmetry
/// of the start hides an entry.
std::vector<double> generic_state(const Model& model) {
  std::vector<double> y(model.state_size());
  model.initial_state(y);
  for (std::size_t k = 0; k < y.size(); ++k) {
    y[k] += std::max(1e-4 * std::abs(y[k]), 1e-6) * std::sin(1.7 * static_cast<double>(k) + 0.3);
  }
  return y;
}

/// Central differences of rhs at y, column by column (step 1e-7 of the component's scale, at
/// least 1e-9: truncation and rounding both far below the tolerance of the comparison).
Eigen::MatrixXd difference_jacobian(const Model& model, const std::vector<double>& y) {
  const std::size_t n = y.size();
  Eigen::MatrixXd fd(n, n);
  std::vector<double> yp = y, ym = y, fp(n), fm(n);
  for (std::size_t c = 0; c < n; ++c) {
    const double h = std::max(1e-7 * std::abs(y[c]), 1e-9);
    yp[c] = y[c] + h;
    ym[c] = y[c] - h;
    model.rhs(0.0, yp, fp);
    model.rhs(0.0, ym, fm);
    yp[c] = ym[c] = y[c];
    for (std::size_t r = 0; r < n; ++r) fd(r, c) = (fp[r] - fm[r]) / (yp[c] + h - (ym[c] - h));
  }
  return fd;
}

/// Largest difference between `jac` and `fd` over the first `rows` rows, per column relative
/// to the largest FD entry of those rows (at least 1).
double column_relative_error(const Eigen::MatrixXd& jac, const Eigen::MatrixXd& fd,
                             Eigen::Index rows) {
  double worst = 0.0;
  for (Eigen::Index c = 0; c < fd.cols(); ++c) {
    const double scale = std::max(fd.col(c).head(rows).cwiseAbs().maxCoeff(), 1.0);
    worst = std::max(worst, (jac.col(c) - fd.col(c)).head(rows).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

/// The rows of the motion: every unknown but the trailing quadratures.
Eigen::Index motion_rows(const Model& model) {
  return static_cast<Eigen::Index>(model.state_size() - model.quadratures());
}

/// Nothing depends on a quadrature: its columns of the differences vanish.
void expect_quadratures_feed_nothing(const Model& model, const Eigen::MatrixXd& fd,
                                     const std::string& name) {
  const Eigen::Index first = motion_rows(model);
  for (Eigen::Index c = first; c < fd.cols(); ++c) {
    EXPECT_EQ(fd.col(c).cwiseAbs().maxCoeff(), 0.0)
        << name << ": column " << c << " of a quadrature is not zero";
  }
}

/// Agreement of analytic and difference Jacobians to 1e-5 of each column's scale: the
/// differences carry ~1e-7 relative truncation and rounding at these steps.
constexpr double kJacobianTolerance = 1e-5;

TEST_P(Contract, DenseJacobianMatchesDifferences) {
  const ModelInfo& info = info_of(GetParam());
  const auto model = at_defaults(info);
  if (model->state_size() == 0 || !model->has_dense_jacobian()) GTEST_SKIP() << "no dense Jacobian";
  const std::vector<double> y = generic_state(*model);
  const std::size_t n = y.size();
  Eigen::MatrixXd jac(n, n);
  model->dense_jacobian(0.0, y, jac);
  const Eigen::MatrixXd fd = difference_jacobian(*model, y);
  EXPECT_LT(column_relative_error(jac, fd, motion_rows(*model)), kJacobianTolerance) << info.name;
  expect_quadratures_feed_nothing(*model, fd, info.name);
}

TEST_P(Contract, SparseJacobianMatchesDifferencesAndItsPatternIsComplete) {
  const ModelInfo& info = info_of(GetParam());
  const auto model = at_defaults(info);
  const std::optional<SparsityPattern> pattern =
      model->state_size() ? model->sparsity() : std::nullopt;
  if (!pattern) GTEST_SKIP() << "no sparse Jacobian";
  const std::size_t n = model->state_size();
  ASSERT_EQ(pattern->size, n) << info.name;
  ASSERT_EQ(pattern->col_start.size(), n + 1) << info.name;
  ASSERT_EQ(static_cast<std::size_t>(pattern->col_start.back()), pattern->nonzeros());
  const std::vector<double> y = generic_state(*model);
  std::vector<double> values(pattern->nonzeros());
  model->sparse_jacobian(0.0, y, values);
  Eigen::MatrixXd sparse = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXi in_pattern = Eigen::MatrixXi::Zero(n, n);
  for (std::size_t c = 0; c < n; ++c) {
    for (auto k = pattern->col_start[c]; k < pattern->col_start[c + 1]; ++k) {
      ASSERT_LT(static_cast<std::size_t>(pattern->row_index[k]), n) << info.name;
      if (k > pattern->col_start[c]) {
        EXPECT_LT(pattern->row_index[k - 1], pattern->row_index[k])
            << info.name << ": column " << c << " unsorted";
      }
      sparse(pattern->row_index[k], c) = values[k];
      in_pattern(pattern->row_index[k], c) = 1;
    }
  }
  const Eigen::MatrixXd fd = difference_jacobian(*model, y);
  EXPECT_LT(column_relative_error(sparse, fd, motion_rows(*model)), kJacobianTolerance)
      << info.name;
  expect_quadratures_feed_nothing(*model, fd, info.name);
  std::size_t missing = 0;
  for (std::size_t c = 0; c < n; ++c) {
    for (std::size_t r = 0; r < static_cast<std::size_t>(motion_rows(*model)); ++r) {
      if (!in_pattern(r, c) && fd(r, c) != 0.0) {
        ++missing;
        ADD_FAILURE() << info.name << ": entry (" << r << ", " << c << ") = " << fd(r, c)
                      << " of the differences lies outside the sparse pattern";
        if (missing > 5) return;
      }
    }
  }
  if (model->has_dense_jacobian()) {
    Eigen::MatrixXd dense(n, n);
    model->dense_jacobian(0.0, y, dense);
    EXPECT_EQ((dense - sparse).cwiseAbs().maxCoeff(), 0.0) << info.name;
  }
}

// ---- observables, events, series -------------------------------------------------------------

/// One run at the defaults through the engine's Integrator, recording series: finish() fills
/// every observable (finite or NaN), events and series keep their widths (CheckedModel).
TEST_P(Contract, RunFillsEveryObservableAndKeepsTheDeclaredWidths) {
  const ModelInfo& info = info_of(GetParam());
  const auto model = at_defaults(info);
  const CheckedModel checked(*model, info);
  Integrator integrator(info.integrator);
  const RunResult result = integrator.run(checked, info, !info.series.empty());
  ASSERT_EQ(result.status, JobStatus::ok) << info.name << ": " << result.message;
  ASSERT_EQ(result.observables.size(), info.observables.size());
  for (std::size_t k = 0; k < result.observables.size(); ++k) {
    const double v = result.observables[k];
    EXPECT_TRUE(std::isfinite(v) || std::isnan(v))
        << info.name << ": " << info.observables[k].name << " = " << v;
  }
  if (model->state_size() > 0 && !info.series.empty()) {
    EXPECT_EQ(result.series.size(), result.series_times.size() * series_width(info)) << info.name;
    EXPECT_GT(result.series_times.size(), 0u) << info.name;
  }
}

TEST_P(Contract, TablesAreComplete) {
  const ModelInfo& info = info_of(GetParam());
  EXPECT_FALSE(info.summary.empty());
  EXPECT_FALSE(info.observables.empty()) << info.name;
  for (const auto* table : {&info.observables, &info.series}) {
    for (const QuantitySpec& q : *table) {
      EXPECT_FALSE(q.unit.empty()) << info.name << ": " << q.name;
      EXPECT_FALSE(q.doc.empty()) << info.name << ": " << q.name;
      EXPECT_GE(q.width, 1u) << info.name << ": " << q.name;
    }
  }
  for (const EventSpec& e : info.events) {
    EXPECT_TRUE(e.direction == -1 || e.direction == 0 || e.direction == 1) << e.name;
  }
  for (const QuantitySpec& s : info.series) {  // named columns: one name each, all different
    if (s.columns.empty()) continue;
    EXPECT_EQ(s.columns.size(), s.width) << info.name << ": " << s.name;
    std::vector<std::string> names = s.columns;
    std::sort(names.begin(), names.end());
    EXPECT_EQ(std::adjacent_find(names.begin(), names.end()), names.end()) << s.name;
  }
  const auto model = at_defaults(info);
  if (model->state_size() == 0) {
    EXPECT_TRUE(info.events.empty()) << info.name << ": a closed form has no events";
  }
}

// A results file's long_name is the label (xarray puts it on every plot axis): short, and
// not the doc again, which is kept whole as the description.
TEST_P(Contract, LabelsAreShort) {
  const ModelInfo& info = info_of(GetParam());
  const auto check = [&](const auto& spec) {
    const std::string& label = label_of(spec);
    EXPECT_FALSE(label.empty()) << info.name << ": " << spec.name;
    EXPECT_LE(label.size(), kMaxLabelLength) << info.name << ": " << spec.name << ": " << label;
    EXPECT_NE(spec.label, spec.doc) << info.name << ": " << spec.name << ": a label the doc is";
  };
  for (const ParameterSpec& p : info.parameters) check(p);
  for (const auto* table : {&info.observables, &info.series}) {
    for (const QuantitySpec& q : *table) check(q);
  }
}

}  // namespace
