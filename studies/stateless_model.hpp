// A model without dynamics (state size 0): the engine skips integration and calls its
// observer's finish() once, which hands over the observables `evaluate` computes there (a
// quasistatic solve: cheap to build, the work runs in finish(), on the job's thread) or values
// known when the model is built (a table row, a theory curve). A model that adds to this, a
// linearisation, derives from it.
#pragma once

#include "model.hpp"

#include <algorithm>
#include <functional>
#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace oddsweep::studies {

class StatelessModel : public Model {
 public:
  /// Writes every observable, in the order of the model's table.
  using Evaluate = std::function<void(std::span<double> observables)>;
  explicit StatelessModel(Evaluate evaluate) : evaluate_(std::move(evaluate)) {}
  /// Hands over `values`, every observable in the order of the model's table.
  explicit StatelessModel(std::vector<double> values)
      : evaluate_([values = std::move(values)](std::span<double> observables) {
          std::copy(values.begin(), values.end(), observables.begin());
        }) {}

  std::size_t state_size() const override { return 0; }
  // No state: nothing to initialise or differentiate.
  void initial_state(std::span<double>) const override {}
  void rhs(double, std::span<const double>, std::span<double>) const override {}
  std::unique_ptr<Observer> observer() const override {
    return std::make_unique<Evaluation>(evaluate_);
  }

 private:
  struct Evaluation final : Observer {
    explicit Evaluation(const Evaluate& e) : evaluate(e) {}
    bool sample(double, std::span<const double>) override { return false; }
    void finish(std::span<double> observables) override { evaluate(observables); }
    const Evaluate& evaluate;
  };
  Evaluate evaluate_;
};

}  // namespace oddsweep::studies
