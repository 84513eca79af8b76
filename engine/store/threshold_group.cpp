// The /threshold group (layout: ResultWriter::write_threshold in store.hpp).
#include "writer_impl.hpp"

#include "search.hpp"

#include <hdf5.h>

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace oddsweep {

void ResultWriter::Impl::write_threshold(const ThresholdResult& threshold) {
  check_first_write("threshold");
  const ThresholdSpec& spec = threshold.spec;
  std::vector<hsize_t> dims;
  for (const auto& axis : threshold.curve_axes) dims.push_back(axis.values.size());
  if (dims.empty()) dims.push_back(1);
  const hsize_t points = element_count(dims);
  if (threshold.points.size() != points) {
    h5.reject("the threshold has " + std::to_string(threshold.points.size()) +
                  " points for curve axes of " + std::to_string(points),
              "this is a bug in the threshold search");
  }
  const Group group = create_group(h5, file.get(), "threshold");
  const hid_t g = group.get();
  const bool growth_rate = spec.criterion == ThresholdCriterion::growth_rate;
  attribute_text(h5, g, "parameter", spec.parameter);
  attribute_text(h5, g, "criterion", growth_rate ? "growth_rate" : "observable");
  if (!growth_rate) {
    attribute_text(h5, g, "observable", spec.observable);
    attribute_number(h5, g, "level", spec.level);
  }
  attribute_text(h5, g, "algorithm", threshold.algorithm);
  attribute_text(h5, g, "note", threshold.note);
  const std::array<double, 2> bracket{spec.lower, spec.upper};
  attribute_array<double>(h5, g, "bracket", bracket);
  attribute_number(h5, g, "xtol", spec.xtol);
  attribute_number<std::int64_t>(h5, g, "scan_points", spec.scan_points);
  attribute_number<std::int64_t>(h5, g, "max_evaluations", spec.max_evaluations);

  std::vector<Dataset> scales;
  if (threshold.curve_axes.empty()) {
    scales.push_back(create_index_scale(h5, g, "point", 1));
    describe(h5, scales.back().get(), "1", "the single threshold point");
  } else {
    for (const auto& axis : threshold.curve_axes) {
      scales.push_back(create_scale(h5, g, axis.name, axis.values, false));
      describe(h5, scales.back().get(), symbol_description(descriptions, axis.name));
    }
  }

  const std::string parameter_unit = symbol_description(descriptions, spec.parameter).units;
  const std::string criterion_unit =
      growth_rate ? "1/s" : symbol_description(descriptions, spec.observable).units;
  // One dataset over the curve of value_of(point): float64, int8 for flags, int32 for
  // counts, strings for text.
  // Each column's long_name is a short label; a longer sentence goes to its description.
  const auto column = [&](const std::string& name, const std::string& units,
                          const std::string& long_name, auto value_of,
                          const std::string& description = {}) {
    write_described(h5, g, name, string_type.get(), dims, scales, units, long_name,
                    values_of(threshold.points, value_of), true, description);
  };
  // Undefined values are NaN, as in the per-job datasets: p*, g(p*) and the crossing mode of
  // a point whose crossing was not found, the mode when the criterion is not the growth
  // rate, the bracket where the scan found no sign change. `evaluations` is a count, true
  // at every point (0 where there was no bracket to refine).
  const double nan = std::numeric_limits<double>::quiet_NaN();
  using Point = ThresholdPoint;
  const auto mode_value = [&](const Point& p, double v) {
    return growth_rate && p.found ? v : nan;
  };
  column("value", parameter_unit, "threshold " + spec.parameter + "*",
         [&](const Point& p) { return p.found ? p.value : nan; });
  column(
      "criterion", criterion_unit, "criterion at the threshold",
      [&](const Point& p) { return p.found ? p.criterion : nan; },
      "criterion at the threshold (0 at an exact crossing)");
  column(
      "found", "1", "crossing located", [&](const Point& p) { return flag(p.found); },
      "a crossing was located: value in [bracket_lower, bracket_upper]");
  column("bracket_lower", parameter_unit, "lower end of the final bracket",
         [](const Point& p) { return p.bracket_lower; });
  column("bracket_upper", parameter_unit, "upper end of the final bracket",
         [](const Point& p) { return p.bracket_upper; });
  column(
      "evaluations", "1", "evaluations of the refinement",
      [](const Point& p) { return static_cast<std::int32_t>(p.evaluations); },
      "criterion evaluations of the refinement (after the scan's)");
  column(
      "hopf", "1", "Hopf crossing", [&](const Point& p) { return flag(p.hopf); },
      "the crossing mode is a complex pair (Hopf bifurcation)");
  column("frequency", "rad/s", "angular frequency of the crossing mode",
         [&](const Point& p) { return mode_value(p, p.frequency); });
  column("period", "s", "period of the crossing mode",
         [&](const Point& p) { return mode_value(p, p.period); });
  column(
      "crossing_speed", parameter_unit == "1" ? "1/s" : "(1/s)/(" + parameter_unit + ")",
      "crossing speed", [&](const Point& p) { return mode_value(p, p.crossing_speed); },
      "d Re(lambda)/d" + spec.parameter + " at the threshold");
  // Hopf criticality (hopf.hpp): l1 in the model's state units, the predicted cycle radius.
  const std::string per_parameter = parameter_unit == "1" ? "1" : "1/(" + parameter_unit + ")";
  column(
      "criticality", "1", "criticality of the Hopf point",
      [](const Point& p) { return criticality_name(p.criticality); },
      "supercritical (l1 < 0), subcritical (l1 > 0), degenerate (l1 = 0 within its error); "
      "empty where not a Hopf point or not computed");
  column(
      "lyapunov_coefficient", "1/[state]^2", "first Lyapunov coefficient l1",
      [&](const Point& p) { return mode_value(p, p.lyapunov_coefficient); },
      "first Lyapunov coefficient l1 = Re(c1)/omega of z' = (mu + i omega) z + c1 z|z|^2, "
      "x = x* + z q + conj(z q), |q| = 1");
  column("lyapunov_error", "1/[state]^2", "estimated error of lyapunov_coefficient",
         [&](const Point& p) { return mode_value(p, p.lyapunov_error); });
  column(
      "radius_squared_slope", "[state]^2 " + per_parameter, "slope of the cycle's r^2",
      [&](const Point& p) { return mode_value(p, p.radius_squared_slope); },
      "predicted cycle x = x* + 2 r Re(q e^{i omega t}) near p*: d r^2/d" + spec.parameter +
          " = -crossing_speed/Re(c1), so the amplitude grows as sqrt(mu/-l1)");
  column("nlopt_result", "1", "NLopt result code", [](const Point& p) { return p.nlopt_result; });
  column("message", "1", "why not found, or notes", [](const Point& p) { return p.message; });
  column(
      "roundoff_limited", "1", "bracket limited by round-off",
      [&](const Point& p) { return flag(p.roundoff_limited); },
      "the bracket reached adjacent doubles before xtol");
}

}  // namespace oddsweep
