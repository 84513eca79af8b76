// The `lyapunov:` block (configs/README.md, "lyapunov"): the schema of what
// engine/orbit/lyapunov computes at every job (the largest Lyapunov exponent, a return map, a
// drift rate with its interval). Read with the rest of the study, so that a mistake in it is
// refused with its file:line:col before any job runs.
#include "study_reader.hpp"

#include <cmath>

namespace oddsweep::study_reading {

namespace {

const std::vector<std::string> kLyapunovKeys = {"transient",  "duration", "renormalise", "batches",
                                                "confidence", "project",  "rate",        "section",
                                                "rtol",       "atol"};
const std::vector<std::string> kSectionKeys = {"series", "column", "level", "direction"};

/// `count` = value / unit when that is a whole number (to 1e-9), else 0.
long whole_multiple(double value, double unit) {
  const double ratio = value / unit;
  const double rounded = std::round(ratio);
  return rounded >= 1 && std::abs(ratio - rounded) <= 1e-9 * rounded ? static_cast<long>(rounded)
                                                                     : 0;
}

}  // namespace

void StudyReader::read_lyapunov(const Map& top) {
  const Entry* entry = top.find("lyapunov");
  if (entry == nullptr) return;
  const Map block(entry->value, &kLyapunovKeys);
  LyapunovSpec spec;
  const Entry& transient =
      block.require("transient", "s from the model's initial state to the start of the average");
  spec.transient = number(transient.value);
  if (!(spec.transient >= 0) || !std::isfinite(spec.transient)) {
    transient.value.fail("needs a duration >= 0 s");
  }
  const Entry& duration = block.require("duration", "s over which the exponent is averaged");
  spec.duration = positive(duration.value);
  spec.renormalise = positive(
      block.require("renormalise", "s between renormalisations of the tangent vector").value);
  const Entry* batches = block.find("batches");
  if (batches != nullptr) {
    spec.batches = static_cast<int>(integer(batches->value, 2, 100'000, " batches"));
  }
  const long intervals = whole_multiple(spec.duration, spec.renormalise);
  if (intervals == 0 || intervals % spec.batches != 0) {
    duration.value.fail("needs a whole number of batches (" + std::to_string(spec.batches) +
                        "), each a whole number of renormalise intervals (" +
                        format_number(spec.renormalise) + " s)");
  }
  if (const Entry* confidence = block.find("confidence")) {
    spec.confidence = number(confidence->value);
    if (!(spec.confidence > 0 && spec.confidence < 1)) {
      confidence->value.fail("needs a probability in (0, 1)");
    }
  }
  if (const Entry* project = block.find("project")) {
    for (const Located& name : items(project->value)) {
      const std::string direction = text(name);
      std::vector<std::string> allowed = names_of(model_->symmetries);
      allowed.insert(allowed.begin(), "time");
      if (!contains(allowed, direction)) {
        name.fail(unknown_name("'" + excerpt(direction) +
                                   "' is neither time (the flow's direction) nor a symmetry of "
                                   "model '" +
                                   model_->name + "'",
                               direction, "allowed", allowed));
      }
      if (contains(spec.project, direction)) name.fail("'" + direction + "' is listed twice");
      spec.project.push_back(direction);
    }
  }
  if (const Entry* rate = block.find("rate")) {
    spec.rate = member_of(rate->value, model_->symmetries, "symmetries", model_->name);
  }
  if (const Entry* section = block.find("section")) {
    const Map cut(section->value, &kSectionKeys);
    SectionSpec& s = spec.section;
    const Entry& series = cut.require("series", "the model's series whose level is the section");
    s.series = member_of(series.value, model_->series, "series", model_->name);
    std::size_t offset = 0;
    const QuantitySpec* chosen = nullptr;
    for (const QuantitySpec& q : model_->series) {
      if (q.name == s.series) {
        chosen = &q;
        break;
      }
      offset += q.width;
    }
    s.column = offset;
    s.column_name = s.series;
    if (const Entry* column = cut.find("column")) {
      const std::string name = text(column->value);
      std::size_t at = 0;
      while (at < chosen->columns.size() && chosen->columns[at] != name) ++at;
      if (at == chosen->columns.size()) {
        column->value.fail(
            unknown_name("series '" + s.series + "' has no column '" + excerpt(name) + "'", name,
                         "columns", chosen->columns));
      }
      s.column = offset + at;
      s.column_name = s.series + "." + name;
    } else if (chosen->width > 1) {
      series.value.fail("series '" + s.series + "' has " + std::to_string(chosen->width) +
                        " columns: name one (column)");
    }
    if (const Entry* level = cut.find("level")) s.level = number(level->value);
    if (const Entry* direction = cut.find("direction")) {
      const long d = integer(direction->value, -1, 1);
      if (d == 0) direction->value.fail("needs +1 (rising) or -1 (falling)");
      s.direction = static_cast<int>(d);
    }
  }
  spec.rtol = study_.integrator.rtol;
  spec.atol = study_.integrator.atol;
  if (const Entry* rtol = block.find("rtol")) spec.rtol = positive(rtol->value);
  if (const Entry* atol = block.find("atol")) spec.atol = positive(atol->value);
  study_.lyapunov = std::move(spec);
}

}  // namespace oddsweep::study_reading
