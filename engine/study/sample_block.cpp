// The sample block of a study: uncertain inputs, their laws and the design that draws them
// (sample.hpp), read with the rest of the study so that its problems too are reported with
// their place before any work.
//
// An input is a model parameter (neither fixed, swept, derived nor an integer) or a new
// pseudo-parameter that a derived expression uses. A model parameter's law must lie inside its
// bounds: the smallest interval holding every draw (sample.hpp's support) within them, so that
// no job fails for a value the study itself drew. A normal or lognormal law is unbounded on
// one side or both, and so only fits a parameter unbounded there; `truncated_normal` is the
// law for a bounded one (the truncation is the study's statement, not the engine's).
#include "study_reader.hpp"

#include "plan.hpp"
#include "sample.hpp"

namespace oddsweep {

namespace study_reading {

namespace {

/// A law's parameters as a study writes them.
const char* distribution_form(DistributionKind kind) {
  switch (kind) {
    case DistributionKind::uniform:
      return "[lower, upper]";
    case DistributionKind::normal:
      return "[mean, std]";
    case DistributionKind::truncated_normal:
      return "[mean, std, lower, upper]";
    case DistributionKind::lognormal:
      return "[mu, sigma] of ln x";
  }
  return "";
}

std::string support_text(const Support& s) {
  const auto end = [](double v) {
    return std::isfinite(v) ? format_number(v) : v < 0 ? "-inf" : "inf";
  };
  return std::string(s.lower_open ? "(" : "[") + end(s.lower) + ", " + end(s.upper) +
         (s.upper_open ? ")" : "]");
}

/// Whether every value of the support lies within the parameter's bounds.
bool support_within(const Support& s, const ParameterSpec& p) {
  const bool lower_ok =
      s.lower > p.lower || (s.lower == p.lower && (!p.lower_open || s.lower_open));
  const bool upper_ok =
      s.upper < p.upper || (s.upper == p.upper && (!p.upper_open || s.upper_open));
  return lower_ok && upper_ok;
}

}  // namespace

Distribution StudyReader::read_distribution(const Entry& input,
                                            const ParameterSpec* parameter) const {
  const Map law(input.value, &kDistributionNames);
  if (law.entries().size() != 1) {
    input.value.fail("give one law: " + join(kDistributionNames));
  }
  const Entry& given = law.entries().front();
  Distribution d;
  d.kind = static_cast<DistributionKind>(choice(given.key, kDistributionNames));
  const std::size_t count = d.kind == DistributionKind::truncated_normal ? 4 : 2;
  d.parameters = numbers(given.value, count, distribution_form(d.kind));
  const auto& p = d.parameters;
  switch (d.kind) {
    case DistributionKind::uniform:
      if (!(p[0] < p[1])) given.value.fail("needs lower < upper");
      break;
    case DistributionKind::truncated_normal:
      if (!(p[2] < p[3])) given.value.fail("needs lower < upper");
      [[fallthrough]];
    case DistributionKind::normal:
    case DistributionKind::lognormal:
      if (!(p[1] > 0)) given.value.fail("needs a standard deviation > 0");
      break;
  }
  if (d.kind == DistributionKind::truncated_normal) {
    // Below about 1e-300 of the normal's mass the inverse distribution function has no digits.
    const double alpha = (p[2] - p[0]) / p[1], beta = (p[3] - p[0]) / p[1];
    if (alpha > 37 || beta < -37) {
      given.value.fail(
          "[lower, upper] lies more than 37 standard deviations from the mean, "
          "where the normal law holds no mass a double resolves");
    }
  }
  if (parameter != nullptr) {
    const Support s = support(d);
    if (!support_within(s, *parameter)) {
      given.value.fail(std::string(distribution_name(d.kind)) + " draws values in " +
                       support_text(s) + ", outside the bounds " + bounds_text(*parameter) +
                       " of " + parameter->name +
                       " (truncated_normal or uniform draws within chosen bounds)");
    }
  }
  return d;
}

void StudyReader::read_sample(const Map& top) {
  const Entry* entry = top.find("sample");
  if (entry == nullptr) return;
  const Map block(entry->value, &kSampleKeys);
  SampleSpec spec;
  for (const char* other : {"refine", "calibrate"}) {
    if (const Entry* given = top.find(other)) {
      given->key.fail("cannot be combined with sample (a study samples or " +
                      std::string(other == std::string("refine") ? "refines" : "calibrates") +
                      "): run them as two studies");
    }
  }

  const Entry& inputs = block.require("inputs", "the uncertain inputs and their laws");
  const Map laws(inputs.value, nullptr);
  if (laws.entries().empty()) inputs.value.fail("empty map: give at least one input");
  for (const Entry& input : laws.entries()) {
    const std::string& name = input.name;
    const int index = model_->parameter_index(name);
    if (fixed_.count(name) > 0 || axes_.count(name) > 0 || constants_.count(name) > 0) {
      input.key.fail("is also " + declared_as(name) + ": a symbol is fixed, swept or sampled");
    }
    const ParameterSpec* parameter = nullptr;
    if (index >= 0) {
      parameter = &model_->parameters[static_cast<std::size_t>(index)];
      if (parameter->integer) input.key.fail("is an integer parameter: a law draws real values");
    } else {
      check_new_symbol(input.key, name);
      pseudo_axes_.push_back(name);
    }
    spec.inputs.push_back({name, read_distribution(input, parameter)});
    axes_.emplace(name, input.key);
    sampled_.emplace(name, input.key);
  }

  if (const Entry* method = block.find("method")) {
    spec.method = static_cast<SampleMethod>(choice(method->value, kSampleMethodNames));
  }
  if (const Entry* design = block.find("design")) {
    spec.design = static_cast<SampleDesignKind>(choice(design->value, kSampleDesignNames));
  }
  const Entry& size =
      block.require("size", "the number of draws, or of base points of a saltelli design");
  spec.size = static_cast<std::uint64_t>(
      integer(size.value, 2, static_cast<long>(kMaxSamplePoints), " draws"));
  spec.seed = static_cast<std::uint64_t>(
      integer(block.require("seed", "the seed of the draws and of the bootstrap").value, 0,
              kMaxExactInteger));

  const std::size_t dimension =
      spec.design == SampleDesignKind::saltelli ? 2 * spec.inputs.size() : spec.inputs.size();
  if (dimension > kMaxSampleDimension) {
    inputs.value.fail("the design needs " + std::to_string(dimension) +
                      " coordinates a point (two an input in a saltelli design), more than the " +
                      std::to_string(kMaxSampleDimension) + " of the Joe-Kuo table");
  }
  const std::uint64_t points = sample_points(spec);
  if (points > kMaxSamplePoints) {
    size.value.fail("the design has " + std::to_string(points) + " sample points, more than " +
                    std::to_string(kMaxSamplePoints));
  }
  if (static_cast<double>(points) * static_cast<double>(job_count_) >
      static_cast<double>(kMaxGridJobs)) {
    size.value.fail("the sample's " + std::to_string(points) + " points over the grid's " +
                    std::to_string(job_count_) + " give more jobs than the limit of " +
                    std::to_string(kMaxGridJobs));
  }
  job_count_ *= points;

  if (const Entry* quantiles = block.find("quantiles")) {
    spec.quantiles.clear();
    const std::vector<Located> elements = items(quantiles->value);
    if (elements.empty()) quantiles->value.fail("empty list (leave the key out for the default)");
    for (const Located& element : elements) {
      const double p = number(element);
      if (!(p > 0 && p < 1)) element.fail("a probability in (0, 1), got " + format_number(p));
      if (!spec.quantiles.empty() && !(p > spec.quantiles.back())) {
        element.fail("probabilities ascend, each once");
      }
      spec.quantiles.push_back(p);
    }
  }
  if (const Entry* bootstrap = block.find("bootstrap")) {
    spec.bootstrap = static_cast<int>(integer(bootstrap->value, 10, 100'000, " resamples"));
  }
  if (const Entry* confidence = block.find("confidence")) {
    spec.confidence = number(confidence->value);
    if (!(spec.confidence > 0 && spec.confidence < 1)) {
      confidence->value.fail("a probability in (0, 1), got " + format_number(spec.confidence));
    }
  }
  study_.sample = std::move(spec);
}

}  // namespace study_reading

}  // namespace oddsweep
