// Sweep expansion and parameter resolution.
//
// Plan: a bijection between job indices and points of the sweep. For a product sweep over
// axes 0..K-1 of lengths n_0..n_{K-1} (file order), job j sits at
//
//     j = ((i_0 n_1 + i_1) n_2 + i_2) ... n_{K-1} + i_{K-1}        (row-major, last fastest)
//
// so every per-job dataset is a C-ordered array of shape (n_0, ..., n_{K-1}). A zip sweep
// walks all axes together: job j takes value j of every axis. No axes: one job.
//
// ParameterResolver: a job's model parameters, in the order of the model's table, are built in
// a fixed sequence of layers, each overriding the one before:
//
//     model defaults -> `parameters` (fixed) -> axis values -> overrides -> derived, in order
//
// Every symbol (model parameters first, then constants and pseudo axes) has a slot in one
// array; the muparser expressions of the derived parameters are bound to those slots once, in
// the constructor, and compiled to bytecode there, so resolve() does no string work: it copies
// the initial array, writes the axis values, evaluates the bytecode and checks the result.
//
// muparser built with g++ defines its constant _pi as 3.141592653589 (12 digits, "for speed");
// every parser here redefines it as the double nearest pi, so that "_pi" in a study means pi.
#include "plan.hpp"

#include "error.hpp"
#include "safe_file.hpp"

#include <muParser.h>

#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>

namespace oddsweep {

std::string parameter_value_problem(const ParameterSpec& spec, double value) {
  if (!std::isfinite(value)) return "is not finite";
  if (!within_bounds(spec, value)) return "is outside the bounds " + bounds_text(spec);
  if (spec.integer && value != std::trunc(value)) return "is not an integer";
  if (spec.integer && std::abs(value) > std::numeric_limits<int>::max()) {
    return "is beyond the largest integer a model takes (" +
           std::to_string(std::numeric_limits<int>::max()) + ")";
  }
  return {};
}

// ---- Plan ---------------------------------------------------------------------------------

// The model is not needed to expand a study that parse_study validated against it.
Plan::Plan(const Study& study, const ModelInfo& /*model*/)
    : axes_(study.axes),
      combine_(study.combine),
      job_count_(1),
      refined_capacity_(study.refine ? study.refine->max_jobs : 0),
      grid_points_(1) {
  if (study.sample) sample_ = std::make_shared<const SampleDesign>(*study.sample);
  if (!axes_.empty() && combine_ == Combine::zip) {
    grid_points_ = axes_.front().values.size();
  } else {
    for (const Axis& axis : axes_) grid_points_ *= axis.values.size();
  }
  job_count_ = grid_points_ * (sample_ ? sample_->size() : 1);
}

std::vector<std::size_t> Plan::shape() const {
  std::vector<std::size_t> lengths;
  if (combine_ == Combine::zip || (axes_.empty() && !sample_)) {
    lengths.push_back(static_cast<std::size_t>(grid_points_));
  } else {
    for (const Axis& axis : axes_) lengths.push_back(axis.values.size());
  }
  if (sample_) lengths.push_back(static_cast<std::size_t>(sample_->size()));
  return lengths;
}

std::vector<std::size_t> Plan::axis_indices(std::uint64_t job) const {
  if (job >= job_count_) {
    throw Error("plan: job " + std::to_string(job) + " does not exist (the plan has " +
                std::to_string(job_count_) + " jobs)");
  }
  if (sample_) job /= sample_->size();
  std::vector<std::size_t> indices(axes_.size(), static_cast<std::size_t>(job));
  if (combine_ == Combine::zip) return indices;
  for (std::size_t k = axes_.size(); k-- > 0;) {
    const std::uint64_t length = axes_[k].values.size();
    indices[k] = static_cast<std::size_t>(job % length);
    job /= length;
  }
  return indices;
}

void Plan::append_points(std::span<const std::vector<double>> points) {
  if (refined_count_ + points.size() > refined_capacity_) {
    throw Error("plan: " + std::to_string(refined_count_ + points.size()) +
                " refined points, more than refine.max_jobs (a bug in the caller)");
  }
  for (const auto& point : points) {
    if (point.size() != axes_.size()) throw Error("plan: a refined point of the wrong size");
    refined_.insert(refined_.end(), point.begin(), point.end());
  }
  refined_count_ += points.size();
}

std::vector<double> Plan::axis_values(std::uint64_t job) const {
  if (job >= job_count_ && job < job_count()) {
    const auto first =
        refined_.begin() + static_cast<std::ptrdiff_t>((job - job_count_) * axes_.size());
    return {first, first + static_cast<std::ptrdiff_t>(axes_.size())};
  }
  const std::vector<std::size_t> indices = axis_indices(job);
  std::vector<double> values(axes_.size());
  for (std::size_t k = 0; k < axes_.size(); ++k) values[k] = axes_[k].values[indices[k]];
  if (sample_) {
    const auto drawn = sample_->point(job % sample_->size());
    values.insert(values.end(), drawn.begin(), drawn.end());
  }
  return values;
}

// ---- ParameterResolver --------------------------------------------------------------------

struct ParameterResolver::Impl {
  struct Formula {
    std::size_t slot;
    std::string expression;
    std::unique_ptr<mu::Parser> parser;  // bound to `symbols`, compiled
  };

  const ModelInfo* model;
  std::vector<double> initial;  ///< every symbol before a job: defaults, fixed values, constants
  std::vector<double> symbols;  ///< working values; its address is bound into the parsers
  std::vector<std::size_t> axis_slots;
  std::vector<Formula> formulas;
  std::vector<const Formula*> formula_of;  ///< per model parameter: its formula, or null
  /// Symbols an override may set: axes, constants, non-derived model parameters.
  std::vector<std::pair<std::string, std::size_t>> overridable;
  std::string last_override;  ///< cache: searches override one name many times
  std::size_t last_override_slot = 0;

  std::size_t override_slot(const std::string& name) {
    if (name == last_override) return last_override_slot;
    for (const auto& [symbol, slot] : overridable) {
      if (symbol == name) {
        last_override = name;
        last_override_slot = slot;
        return slot;
      }
    }
    throw ModelError("cannot override '" + name +
                     "': it is not an axis, a constant or a "
                     "non-derived parameter of model '" +
                     model->name + "'");
  }
};

ParameterResolver::ParameterResolver(const Study& study, const ModelInfo& model)
    : impl_(std::make_unique<Impl>()) {
  Impl& r = *impl_;
  r.model = &model;
  std::map<std::string, std::size_t> slot_of;
  for (std::size_t i = 0; i < model.parameters.size(); ++i) {
    slot_of.emplace(model.parameters[i].name, i);
    r.initial.push_back(model.parameters[i].default_value);
  }
  const auto add_pseudo = [&](const std::string& name, double value) {
    if (slot_of.emplace(name, r.initial.size()).second) r.initial.push_back(value);
  };
  for (const auto& [name, value] : study.constants) add_pseudo(name, value);
  for (const Axis& axis : study.axes) add_pseudo(axis.name, 0.0);
  if (study.sample) {
    for (const UncertainInput& input : study.sample->inputs) add_pseudo(input.name, 0.0);
  }
  for (const auto& [name, value] : study.parameters) r.initial[slot_of.at(name)] = value;
  for (const Axis& axis : study.axes) r.axis_slots.push_back(slot_of.at(axis.name));
  if (study.sample) {
    for (const UncertainInput& input : study.sample->inputs) {
      r.axis_slots.push_back(slot_of.at(input.name));
    }
  }
  r.symbols = r.initial;

  std::set<std::string> derived;
  for (const DerivedParameter& d : study.derived) derived.insert(d.name);
  for (const auto& [name, slot] : slot_of) {
    if (derived.count(name) == 0) r.overridable.emplace_back(name, slot);
  }

  r.formulas.reserve(study.derived.size());
  for (const DerivedParameter& d : study.derived) {
    auto parser = std::make_unique<mu::Parser>();
    try {
      parser->DefineConst("_pi", std::numbers::pi);
      parser->SetExpr(d.expression);
      std::vector<std::string> used;  // copied: DefineVar resets the parser's used-variable map
      for (const auto& [name, address] : parser->GetUsedVar()) used.push_back(name);
      for (const std::string& name : used) {
        const auto slot = slot_of.find(name);
        if (slot == slot_of.end()) {
          throw ModelError("derived parameter " + d.name + " = \"" +
                           excerpt(d.expression, kMaxQuotedExpression) + "\": unknown symbol '" +
                           name + "'");
        }
        parser->DefineVar(name, &r.symbols[slot->second]);
      }
      parser->Eval();  // compiles to bytecode now, so no job ever parses a string
    } catch (const mu::Parser::exception_type& error) {
      throw ModelError("derived parameter " + d.name + " = \"" +
                       excerpt(d.expression, kMaxQuotedExpression) + "\": " + error.GetMsg());
    }
    r.formulas.push_back({slot_of.at(d.name), d.expression, std::move(parser)});
  }
  r.formula_of.assign(model.parameters.size(), nullptr);
  for (const Impl::Formula& f : r.formulas) r.formula_of[f.slot] = &f;
}

ParameterResolver::~ParameterResolver() = default;

std::vector<double> ParameterResolver::resolve(std::span<const double> axis_values,
                                               const std::string& override_name,
                                               double override_value) {
  const std::pair<std::string, double> single{override_name, override_value};
  return resolve(axis_values, std::span(&single, override_name.empty() ? 0 : 1));
}

std::vector<double> ParameterResolver::resolve(
    std::span<const double> axis_values,
    std::span<const std::pair<std::string, double>> overrides) {
  Impl& r = *impl_;
  if (axis_values.size() != r.axis_slots.size()) {
    throw ModelError("resolve: got " + std::to_string(axis_values.size()) +
                     " axis values for a plan of " + std::to_string(r.axis_slots.size()) + " axes");
  }
  std::copy(r.initial.begin(), r.initial.end(), r.symbols.begin());
  for (std::size_t k = 0; k < axis_values.size(); ++k) r.symbols[r.axis_slots[k]] = axis_values[k];
  for (const auto& [name, value] : overrides) r.symbols[r.override_slot(name)] = value;
  for (Impl::Formula& f : r.formulas) r.symbols[f.slot] = f.parser->Eval();

  const std::size_t count = r.model->parameters.size();
  std::vector<double> values(r.symbols.begin(), r.symbols.begin() + static_cast<long>(count));
  for (std::size_t i = 0; i < count; ++i) {
    const ParameterSpec& spec = r.model->parameters[i];
    const std::string problem = parameter_value_problem(spec, values[i]);
    if (problem.empty()) continue;
    std::string message =
        "parameter " + spec.name + " = " + format_number(values[i]) + " " + problem;
    if (r.formula_of[i] != nullptr) {
      message += " (derived: " + spec.name + " = " +
                 excerpt(r.formula_of[i]->expression, kMaxQuotedExpression) + ")";
    }
    throw ModelError(message);
  }
  return values;
}

}  // namespace oddsweep
