// Helpers of the model tests in tests/studies/: a model's default parameters with some
// replaced, one run of a model instance with its observables by name, the registry of every
// model, the path and text of a config, and a study's threshold search.
#pragma once

#include "integrate.hpp"
#include "plan.hpp"
#include "register.hpp"
#include "registry.hpp"
#include "search.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies::test_support {

using Overrides = std::vector<std::pair<std::string, double>>;

/// The model's default values with `overrides` replaced; a test fails on an unknown name.
inline ParameterValues with_overrides(const ModelInfo& info, const Overrides& overrides) {
  std::vector<double> values = info.default_values();
  for (const auto& [name, value] : overrides) {
    const int index = info.parameter_index(name);
    EXPECT_GE(index, 0) << name;
    if (index >= 0) values[static_cast<std::size_t>(index)] = value;
  }
  return ParameterValues(info.parameters, values);
}

/// The model's integrator defaults with t_end replaced by `t_end` where it is > 0.
inline IntegratorSettings integrator_until(const ModelInfo& info, double t_end) {
  IntegratorSettings settings = info.integrator;
  if (t_end > 0.0) settings.t_end = t_end;
  return settings;
}

/// The observables of a closed-form model (state size 0) of `info` at its defaults with
/// `overrides`, as its observer's finish() hands them over (what the engine stores).
inline std::vector<double> closed_form_observables(const ModelInfo& info,
                                                   const Overrides& overrides) {
  const std::unique_ptr<Model> model = info.create(with_overrides(info, overrides));
  EXPECT_EQ(model->state_size(), 0u) << info.name;
  std::vector<double> observables(info.observables.size());
  model->observer()->finish(observables);
  return observables;
}

/// One run of a model of class M (constructible from ParameterValues), built from the
/// model's defaults with `overrides`, integrated with `settings`.
template <class M>
class ModelRun {
 public:
  ModelRun(const ModelInfo& info, const Overrides& overrides, const IntegratorSettings& settings,
           bool record = false)
      : info_(info), model_(with_overrides(info, overrides)) {
    Integrator integrator(settings);
    result_ = integrator.run(model_, info_, record);
  }
  /// The observable `name` (the test fails on an unknown name).
  double operator[](const std::string& name) const {
    const int index = info_.observable_index(name);
    EXPECT_GE(index, 0) << name;
    return index >= 0 ? result_.observables[static_cast<std::size_t>(index)] : 0.0;
  }
  const RunResult& result() const { return result_; }
  const M& model() const { return model_; }

 private:
  const ModelInfo& info_;
  M model_;
  RunResult result_;
};

/// Largest error of a model's analytic sparse Jacobian against central differences at y, over
/// the rows and columns 0 .. checked - 1 (steps 1e-7 for the first `positions` columns, in m,
/// 1e-5 for the others, in m/s: roundoff and truncation both < 1e-7), per entry relative to
/// max(|FD entry|, 1e-3 x its column's largest entry). Entries outside the pattern must be
/// exactly zero in the differences (the pattern is exact), and the dense Jacobian must equal
/// the sparse one.
inline double jacobian_error(const Model& model, const std::vector<double>& y,
                             std::size_t positions, std::size_t checked) {
  const std::size_t n = model.state_size();
  const SparsityPattern pattern = *model.sparsity();
  std::vector<double> values(pattern.nonzeros());
  model.sparse_jacobian(0.0, y, values);
  Eigen::MatrixXd sparse = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXi in_pattern = Eigen::MatrixXi::Zero(n, n);
  for (std::size_t c = 0; c < n; ++c) {
    for (auto k = pattern.col_start[c]; k < pattern.col_start[c + 1]; ++k) {
      sparse(pattern.row_index[k], c) = values[k];
      in_pattern(pattern.row_index[k], c) = 1;
    }
  }
  Eigen::MatrixXd dense(n, n);
  model.dense_jacobian(0.0, y, dense);
  EXPECT_EQ((dense - sparse).cwiseAbs().maxCoeff(), 0.0);
  double worst = 0;
  std::vector<double> yp = y, ym = y, fp(n), fm(n);
  for (std::size_t c = 0; c < checked; ++c) {
    const double h = c < positions ? 1e-7 : 1e-5;
    yp[c] = y[c] + h;
    ym[c] = y[c] - h;
    model.rhs(0.0, yp, fp);
    model.rhs(0.0, ym, fm);
    yp[c] = ym[c] = y[c];
    Eigen::VectorXd fd(checked);
    for (std::size_t r = 0; r < checked; ++r) fd[r] = (fp[r] - fm[r]) / (2 * h);
    const double column = fd.cwiseAbs().maxCoeff();
    for (std::size_t r = 0; r < checked; ++r) {
      if (!in_pattern(r, c)) {
        EXPECT_EQ(fd[r], 0.0) << "entry (" << r << ", " << c << ") missing from the pattern";
        continue;
      }
      const double scale = std::max(std::abs(fd[r]), 1e-3 * column);
      if (scale > 0) worst = std::max(worst, std::abs(sparse(r, c) - fd[r]) / scale);
    }
  }
  return worst;
}

/// Every model of studies/, as the executable registers them.
inline ModelRegistry all_models() {
  ModelRegistry registry;
  register_models(registry);
  return registry;
}

/// configs/<name> of this checkout.
inline std::string config_path(const std::string& name) {
  return std::string(ODDSWEEP_SOURCE_DIR) + "/configs/" + name;
}

/// The whole text of the file at `path` (a config to edit before parsing it).
inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The threshold search of `study` (of a model of studies/) as `oddsweep run` does it.
inline ThresholdResult threshold_of(const Study& study, int threads) {
  const ModelRegistry models = all_models();
  const ModelInfo& info = models.find(study.model);
  return locate_threshold(study, info, Plan(study, info), threads);
}

}  // namespace oddsweep::studies::test_support
