// The `orbit:` block (configs/README.md, "orbit"): the schema of what engine/orbit computes at
// every job (a periodic or relative periodic orbit from a transient's seed or the rest state's
// Hopf mode, by one shot or `segments` of a period) and, with
// `continuation`, along a branch from the threshold's Hopf point, or (`start_step`) from each
// job's orbit. Read with the rest of the
// study, so that a mistake in it is refused with its file:line:col before any job runs.
#include "study_reader.hpp"

namespace oddsweep::study_reading {

namespace {

const std::vector<std::string> kSeedNames = {"transient", "hopf"};
const std::vector<std::string> kOrbitKeys = {
    "transient",      "max_period",   "symmetries", "trivial",   "tolerance",
    "max_iterations", "rtol",         "atol",       "monodromy", "stability_margin",
    "jobs",           "continuation", "rolls",      "segments",  "seed"};
const std::vector<std::string> kMonodromyNames = {"sensitivities", "differences"};
const std::vector<std::string> kContinuationKeys = {"bounds",     "step",       "start_amplitude",
                                                    "max_points", "parameter",  "start_step",
                                                    "grid",       "multipliers"};
const std::vector<std::string> kMultiplierChoices = {"every", "none"};

}  // namespace

void StudyReader::read_orbit(const Map& top) {
  const Entry* entry = top.find("orbit");
  if (entry == nullptr) return;
  const Map orbit(entry->value, &kOrbitKeys);
  OrbitSpec spec;
  if (const Entry* seed = orbit.find("seed")) spec.hopf_seed = choice(seed->value, kSeedNames) == 1;
  if (spec.hopf_seed) {
    // the seed is the rest state's mode: no transient, no return to look for
    for (const char* key : {"transient", "max_period"}) {
      if (const Entry* given = orbit.find(key)) {
        given->key.fail("seed: hopf starts from the rest state's Hopf mode, not a transient");
      }
    }
  } else {
    const Entry& transient =
        orbit.require("transient", "s from the model's initial state to the seed of the orbit");
    spec.transient = number(transient.value);
    if (!(spec.transient >= 0)) transient.value.fail("needs a duration >= 0 s");
    spec.max_period = positive(
        orbit.require("max_period", "s within which the seed's return is looked for").value);
  }
  if (const Entry* segments = orbit.find("segments")) {
    spec.segments = static_cast<int>(integer(segments->value, 1, 1000, " segments"));
  }
  if (const Entry* symmetries = orbit.find("symmetries")) {
    for (const Located& name : items(symmetries->value)) {
      const std::string symmetry = member_of(name, model_->symmetries, "symmetries", model_->name);
      if (contains(spec.symmetries, symmetry)) name.fail("'" + symmetry + "' is listed twice");
      spec.symmetries.push_back(symmetry);
    }
  }
  if (const Entry* rolls = orbit.find("rolls")) {
    spec.rolls = static_cast<int>(integer(rolls->value, -1000, 1000, " rolls"));
    if (model_->discrete_symmetry.empty() && spec.rolls != 0) {
      rolls->key.fail("model '" + model_->name + "' declares no discrete symmetry to roll by");
    }
    if (spec.hopf_seed && spec.rolls != 0) {
      rolls->key.fail("a cycle born at a Hopf point closes without rolling: use seed: transient");
    }
  }
  if (const Entry* trivial = orbit.find("trivial")) {
    spec.trivial = static_cast<int>(integer(trivial->value, 1, 1'000'000, " multipliers"));
  }
  if (const Entry* tolerance = orbit.find("tolerance")) {
    spec.tolerance = positive(tolerance->value);
  }
  if (const Entry* iterations = orbit.find("max_iterations")) {
    spec.max_iterations = static_cast<int>(integer(iterations->value, 1, 10'000, " iterations"));
  }
  if (const Entry* rtol = orbit.find("rtol")) spec.rtol = positive(rtol->value);
  if (const Entry* atol = orbit.find("atol")) spec.atol = positive(atol->value);
  if (const Entry* monodromy = orbit.find("monodromy")) {
    spec.finite_differences = choice(monodromy->value, kMonodromyNames) == 1;
  }
  if (const Entry* margin = orbit.find("stability_margin")) {
    spec.stability_margin = positive(margin->value);
  }
  if (const Entry* jobs = orbit.find("jobs")) spec.jobs = boolean(jobs->value);
  if (const Entry* continuation = orbit.find("continuation")) {
    const Map branch(continuation->value, &kContinuationKeys);
    BranchSpec b;
    const Entry* start_step = branch.find("start_step");
    if (start_step != nullptr) {
      // From each job's orbit: the parameter named, a model parameter the study does not derive.
      b.start_step = number(start_step->value);
      if (b.start_step == 0) start_step->value.fail("needs a nonzero step");
      if (!spec.jobs) start_step->key.fail("a branch from the jobs' orbits needs jobs: true");
      const Entry& parameter =
          branch.require("parameter", "the model parameter the branch follows");
      b.parameter = text(parameter.value);
      if (model_->parameter_index(b.parameter) < 0) {
        parameter.value.fail("model '" + model_->name + "' has no parameter '" + b.parameter + "'");
      }
      for (const DerivedParameter& d : study_.derived) {
        if (d.name == b.parameter) parameter.value.fail("'" + b.parameter + "' is derived");
      }
    } else {
      if (!study_.threshold || study_.threshold->criterion != ThresholdCriterion::growth_rate) {
        continuation->key.fail(
            "a branch starts at the Hopf point of a `threshold` block with criterion: "
            "growth_rate (add one), or at each job's orbit (give start_step and parameter)");
      }
      if (const Entry* parameter = branch.find("parameter")) {
        parameter->key.fail("the branch from a Hopf point follows the threshold's parameter");
      }
      b.parameter = study_.threshold->parameter;
    }
    const Entry& bounds =
        branch.require("bounds", "[lower, upper] of " + b.parameter + " along the branch");
    const std::vector<double> ends = numbers(bounds.value, 2, "[lower, upper]");
    b.lower = ends[0];
    b.upper = ends[1];
    if (!(b.lower < b.upper)) bounds.value.fail("needs lower < upper");
    const int index = model_->parameter_index(b.parameter);
    if (index >= 0) check_parameter_values(bounds.value, model_->parameters[index], ends);
    b.step = positive(branch
                          .require("step", "the arclength step, in units of " + b.parameter +
                                               " (the state's steps are scaled alike)")
                          .value);
    if (start_step == nullptr) {
      b.start_amplitude =
          positive(branch
                       .require("start_amplitude",
                                "the radius of the first cycle from the Hopf point's l1 law")
                       .value);
    } else if (const Entry* amplitude = branch.find("start_amplitude")) {
      amplitude->key.fail("a branch from the jobs' orbits starts at start_step, not a radius");
    }
    if (const Entry* points = branch.find("max_points")) {
      b.max_points = static_cast<int>(integer(points->value, 2, 100'000, " points"));
    }
    if (const Entry* grid = branch.find("grid")) b.grid = positive(grid->value);
    if (const Entry* multipliers = branch.find("multipliers")) {
      b.multipliers = choice(multipliers->value, kMultiplierChoices) == 0;
    }
    spec.continuation = b;
  } else if (!spec.jobs) {
    orbit.require("continuation", "with jobs: false the block's only result is the branch");
  }
  study_.orbit = std::move(spec);
}

}  // namespace oddsweep::study_reading
