// A model without dynamics (state size 0): the engine skips integration and calls its
// observer's finish() once, which hands over the observables `evaluate` computes there (a
// table row, a quasistatic solve). Cheap to build: the work runs in finish(), on the job's
// thread.
#pragma once

#include "model.hpp"

#include <functional>
#include <memory>
#include <span>
#include <utility>

namespace oddsweep::studies {

class ClosedForm final : public Model {
 public:
  /// Writes every observable, in the order of the model's table.
  using Evaluate = std::function<void(std::span<double> observables)>;
  explicit ClosedForm(Evaluate evaluate) : evaluate_(std::move(evaluate)) {}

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
