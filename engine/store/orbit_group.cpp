// The /orbit group (layout: ResultWriter::write_orbits in store.hpp): every grid job's
// periodic orbit (engine/orbit/job_orbits.hpp), over the sweep's own dimensions.
#include "writer_impl.hpp"

#include "job_orbits.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

namespace {

// What the per-job orbits and the branches' points both store: a short label, the sentence.
const Description kLargestNontrivial("1", "largest nontrivial |mu|",
                                     "largest modulus of the nontrivial Floquet multipliers");
const Description kTrivialDeviation(
    "1", "deviation of the trivial |mu| from 1",
    "max ||mu| - 1| over the trivial multipliers (their distance from the unit circle)");
const Description kTrivialMultiplier(
    "1", "1: one of the trivial multipliers",
    "1: one of the `trivial` multipliers closest to 1 (time shift, symmetries, conserved "
    "quantities)");

/// The shift per period (in `unit`) of a relative periodic `kind` ("orbit", "cycle") along
/// `symmetry`.
Description shift_description(const std::string& symmetry, const std::string& unit,
                              const std::string& kind) {
  return {unit, "shift of " + symmetry + " per period",
          "the " + kind + " closes up to " + symmetry + " by this shift per period"};
}

/// A model observable evaluated on the periodic `kind` ("orbit", "cycle").
Description on_orbit_description(const Descriptions& descriptions, const std::string& observable,
                                 const std::string& kind) {
  const Description d = symbol_description(descriptions, observable);
  return {d.units, observable + " on the " + kind,
          (d.description.empty() ? d.long_name : d.description) + " (on the " + kind + ")"};
}

}  // namespace

void ResultWriter::Impl::write_sweep_scales(hid_t group, std::vector<Dataset>& scales,
                                            std::vector<hsize_t>& dims) {
  const Plan& plan = job_points;
  if (plan.combine() == Combine::product && !plan.axes().empty()) {
    for (const auto& axis : plan.axes()) {
      scales.push_back(create_scale(h5, group, axis.name, axis.values, false));
      const auto [units, long_name, doc] = symbol_description(descriptions, axis.name);
      describe(h5, scales.back().get(), units, long_name);
      dims.push_back(axis.values.size());
    }
  } else {
    scales.push_back(create_index_scale(h5, group, "job", plan.grid_job_count()));
    describe(h5, scales.back().get(), "1", "job index");
    dims.push_back(plan.grid_job_count());
  }
}

void ResultWriter::Impl::check_grid_rows(const std::string& stage, std::size_t rows) const {
  if (rows != job_points.grid_job_count()) {
    h5.reject("the " + stage + " table has " + std::to_string(rows) + " jobs for a grid of " +
                  std::to_string(job_points.grid_job_count()),
              "this is a bug in the " + stage + " stage");
  }
}

void ResultWriter::write_orbits(const OrbitTable& table) {
  QuietHdf5 quiet;
  impl_->write_orbits(table);
}

void ResultWriter::Impl::write_branches(const OrbitTable& table, hid_t orbit) {
  const BranchSpec& spec = *table.spec.continuation;
  const Group group = create_group(h5, orbit, "branch");
  const hid_t g = group.get();
  attribute_text(h5, g, "parameter", spec.parameter);
  const std::array<double, 2> bounds{spec.lower, spec.upper};
  attribute_array<double>(h5, g, "bounds", bounds);
  attribute_number(h5, g, "step", spec.step);
  attribute_number(h5, g, "start_amplitude", spec.start_amplitude);
  attribute_number<std::int64_t>(h5, g, "max_points", spec.max_points);
  attribute_number(h5, g, "grid", spec.grid);
  attribute_text(h5, g, "multipliers", spec.multipliers ? "every" : "none");
  const std::string parameter_unit = symbol_description(descriptions, spec.parameter).units;

  const hsize_t branches = table.branches.size();
  hsize_t longest = 0, most = 0;
  for (const StudyBranch& b : table.branches) {
    longest = std::max<hsize_t>(longest, b.branch.points.size());
    for (const BranchPoint& p : b.branch.points) {
      most = std::max<hsize_t>(most, static_cast<hsize_t>(p.orbit.multipliers.size()));
    }
  }
  std::vector<Dataset> scales;
  scales.push_back(create_index_scale(h5, g, "branch", branches));
  describe(h5, scales.back().get(),
           Description("1", "branch of cycles", "branch: one per point of the threshold's curve"));
  scales.push_back(create_index_scale(h5, g, "branch_point", longest));
  describe(h5, scales.back().get(),
           Description("1", "point of the branch", "point along the branch, from its Hopf point"));
  scales.push_back(create_index_scale(h5, g, "multiplier", most));
  describe(h5, scales.back().get(), "1", "Floquet multiplier, descending modulus");
  const std::span<const Dataset> all(scales);

  // Per branch: the curve's axis values, the Hopf point, why it ends.
  const std::array<hsize_t, 1> per_branch{branches};
  const auto branch_column = [&](const std::string& name, const std::string& units,
                                 const std::string& long_name, auto value_of) {
    write_described(h5, g, name, string_type.get(), per_branch, all.first(1), units, long_name,
                    values_of(table.branches, value_of), true);
  };
  for (std::size_t a = 0; a < table.branch_axes.size(); ++a) {
    const auto [units, long_name, doc] = symbol_description(descriptions, table.branch_axes[a]);
    branch_column(table.branch_axes[a], units, long_name,
                  [&](const StudyBranch& b) { return b.axis_values[a]; });
  }
  branch_column("hopf_" + spec.parameter, parameter_unit, "the Hopf point the branch starts at",
                [](const StudyBranch& b) { return b.branch.hopf_parameter; });
  branch_column("end", "1", "why the branch ends",
                [](const StudyBranch& b) { return b.branch.end; });
  branch_column("points", "1", "points of the branch", [](const StudyBranch& b) {
    return static_cast<std::int32_t>(b.branch.points.size());
  });

  // Per branch point, NaN (or "") beyond a branch's length.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::array<hsize_t, 2> dims{branches, longest};
  const auto point_column = [&](const std::string& name, const std::string& units,
                                const std::string& long_name, auto value_of, auto missing,
                                const std::string& description = {}) {
    std::vector<decltype(missing)> values;
    for (const StudyBranch& b : table.branches) {
      for (hsize_t k = 0; k < longest; ++k) {
        values.push_back(k < b.branch.points.size() ? value_of(b, static_cast<std::size_t>(k))
                                                    : missing);
      }
    }
    write_described(h5, g, name, string_type.get(), dims, all.first(2), units, long_name, values,
                    true, description);
  };
  using B = StudyBranch;
  const auto orbit_of = [](const B& b, std::size_t k) -> const Orbit& {
    return b.branch.points[k].orbit;
  };
  point_column(
      spec.parameter, parameter_unit, spec.parameter + " of the branch point",
      [](const B& b, std::size_t k) { return b.branch.points[k].parameter; }, nan);
  point_column(
      "period", "s", "period T of the cycle",
      [&](const B& b, std::size_t k) { return orbit_of(b, k).period; }, nan);
  point_column(
      "stability", "1", "stable, unstable or critical",
      [&](const B& b, std::size_t k) {
        return std::string(stability_name(orbit_of(b, k).stability));
      },
      std::string());
  point_column(
      "largest_nontrivial", "1", kLargestNontrivial.long_name,
      [&](const B& b, std::size_t k) { return orbit_of(b, k).largest_nontrivial; }, nan,
      kLargestNontrivial.description);
  point_column(
      "trivial_deviation", "1", kTrivialDeviation.long_name,
      [&](const B& b, std::size_t k) { return orbit_of(b, k).trivial_deviation; }, nan,
      kTrivialDeviation.description);
  for (std::size_t j = 0; j < table.symmetries.size(); ++j) {
    const Description shift =
        shift_description(table.symmetries[j], table.symmetry_units[j], "cycle");
    point_column(
        "shift_" + table.symmetries[j], shift.units, shift.long_name,
        [&](const B& b, std::size_t k) {
          const Orbit& o = orbit_of(b, k);
          return j < o.shifts.size() ? o.shifts[j] : nan;
        },
        nan, shift.description);
  }
  for (std::size_t o = 0; o < table.observables.size(); ++o) {
    const Description d = on_orbit_description(descriptions, table.observables[o], "cycle");
    point_column(
        "observable_" + table.observables[o], d.units, d.long_name,
        [&](const B& b, std::size_t k) {
          return k < b.observables.size() ? b.observables[k][o] : nan;
        },
        nan, d.description);
  }
  // Multipliers over (branch, branch_point, multiplier).
  const std::array<hsize_t, 3> mdims{branches, longest, most};
  const auto multiplier_column = [&](const std::string& name, const std::string& long_name,
                                     auto value_of, auto missing) {
    std::vector<decltype(missing)> values;
    for (const StudyBranch& b : table.branches) {
      for (hsize_t k = 0; k < longest; ++k) {
        for (hsize_t i = 0; i < most; ++i) {
          const bool has =
              k < b.branch.points.size() &&
              static_cast<Eigen::Index>(i) < b.branch.points[k].orbit.multipliers.size();
          values.push_back(has ? value_of(b.branch.points[k].orbit, static_cast<Eigen::Index>(i))
                               : missing);
        }
      }
    }
    write_described(h5, g, name, string_type.get(), mdims, all, "1", long_name, values, true);
  };
  multiplier_column(
      "multiplier_real", "Re of the Floquet multiplier",
      [](const Orbit& o, Eigen::Index i) { return o.multipliers(i).real(); }, nan);
  multiplier_column(
      "multiplier_imag", "Im of the Floquet multiplier",
      [](const Orbit& o, Eigen::Index i) { return o.multipliers(i).imag(); }, nan);
  multiplier_column(
      "multiplier_trivial", kTrivialMultiplier.long_name,
      [](const Orbit& o, Eigen::Index i) {
        return flag(o.trivial[static_cast<std::size_t>(i)] != 0);
      },
      flag(false));

  // The bifurcations of every branch, one table along `bifurcation`.
  struct Found {
    std::int32_t branch;
    BranchBifurcation b;
  };
  std::vector<Found> found;
  for (std::size_t i = 0; i < table.branches.size(); ++i) {
    for (const BranchBifurcation& b : table.branches[i].branch.bifurcations) {
      found.push_back({static_cast<std::int32_t>(i), b});
    }
  }
  const Dataset bifurcation_scale = create_index_scale(h5, g, "bifurcation", found.size());
  describe(h5, bifurcation_scale.get(),
           Description("1", "bifurcation of cycles", "bifurcation of cycles found along a branch"));
  const std::array<hsize_t, 1> per_found{found.size()};
  const auto found_column = [&](const std::string& name, const std::string& units,
                                const std::string& long_name, auto value_of,
                                const std::string& description = {}) {
    write_described(h5, g, name, string_type.get(), per_found,
                    std::span<const Dataset>(&bifurcation_scale, 1), units, long_name,
                    values_of(found, value_of), true, description);
  };
  found_column("bifurcation_branch", "1", "the branch it lies on",
               [](const Found& f) { return f.branch; });
  found_column(
      "bifurcation_kind", "1", "kind of bifurcation", [](const Found& f) { return f.b.kind; },
      "fold (a multiplier passes +1), period_doubling (-1) or torus (a complex pair)");
  found_column("bifurcation_" + spec.parameter, parameter_unit, "where it lies",
               [](const Found& f) { return f.b.parameter; });
  found_column("bifurcation_period", "s", "the cycle's period there",
               [](const Found& f) { return f.b.period; });
  found_column(
      "bifurcation_located", "1", "located to its tolerance",
      [](const Found& f) { return flag(f.b.located); },
      "1: located to its tolerance (refined on the branch); 0: between the branch points");
  found_column("bifurcation_after", "1", "the branch point before it",
               [](const Found& f) { return static_cast<std::int32_t>(f.b.after); });
}

void ResultWriter::Impl::write_orbits(const OrbitTable& table) {
  check_first_write("orbit");
  if (table.spec.jobs) check_grid_rows("orbit", table.jobs.size());
  const Group group = create_group(h5, file.get(), "orbit");
  const hid_t g = group.get();
  const OrbitSpec& spec = table.spec;
  attribute_number(h5, g, "transient", spec.transient);
  attribute_number(h5, g, "max_period", spec.max_period);
  attribute_number(h5, g, "tolerance", spec.tolerance);
  attribute_number<std::int64_t>(h5, g, "max_iterations", spec.max_iterations);
  attribute_number(h5, g, "rtol", spec.rtol);
  attribute_number(h5, g, "atol", spec.atol);
  attribute_text(h5, g, "monodromy", spec.finite_differences ? "differences" : "sensitivities");
  attribute_number(h5, g, "stability_margin", spec.stability_margin);
  attribute_number<std::int64_t>(h5, g, "trivial", table.trivial);
  attribute_text(h5, g, "symmetries", join(table.symmetries, ","));
  attribute_number<std::int64_t>(h5, g, "rolls", spec.rolls);
  attribute_number<std::int64_t>(h5, g, "segments", spec.segments);
  attribute_text(h5, g, "seed", spec.hopf_seed ? "hopf" : "transient");

  if (table.spec.continuation) write_branches(table, g);
  if (!table.spec.jobs) return;

  // The multipliers' own dimension after the sweep's (descending modulus).
  using Row = JobOrbit;
  const JobDatasets<Row> jobs(*this, g, table.jobs, "multiplier", table.multipliers,
                              "Floquet multiplier, descending modulus");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto on_orbit = [&](const Row& r, double v) { return r.orbit.converged() ? v : nan; };
  jobs.column(
      "status", "1", "orbit status",
      [](const Row& r) { return std::string(orbit_status_name(r.orbit.status)); },
      "converged, not_converged, integration_failed, equilibrium (Newton found a rest state) "
      "or no_seed");
  jobs.column(
      "converged", "1", "orbit converged", [](const Row& r) { return flag(r.orbit.converged()); },
      "the orbit converged (period, multipliers and observables valid)");
  jobs.column(
      "reason", "1", "why not converged", [](const Row& r) { return r.orbit.reason; },
      "why the orbit did not converge (empty when it did)");
  jobs.column("source", "1", "where the Newton solve started",
              [](const Row& r) { return r.orbit.source; });
  jobs.column("iterations", "1", "Newton iterations",
              [](const Row& r) { return static_cast<std::int32_t>(r.orbit.iterations); });
  jobs.column(
      "residual", "[state]", "shooting residual", [](const Row& r) { return r.orbit.residual; },
      "max |g(-s) x(T) - x(0)| at the end of the solve");
  jobs.column("solver_steps", "1", "integration steps of every shot",
              [](const Row& r) { return static_cast<std::int64_t>(r.orbit.steps); });
  jobs.column("period", "s", "period T of the orbit",
              [&](const Row& r) { return on_orbit(r, r.orbit.period); });
  jobs.column("frequency", "rad/s", "2 pi / T",
              [&](const Row& r) { return on_orbit(r, 2 * std::acos(-1.0) / r.orbit.period); });
  jobs.column(
      "stability", "1", "stability of the orbit",
      [](const Row& r) {
        return std::string(r.orbit.converged() ? stability_name(r.orbit.stability) : "");
      },
      "stable (every nontrivial multiplier inside the unit circle by stability_margin), "
      "unstable (one outside), critical; empty where not converged");
  jobs.column(
      "largest_nontrivial", "1", kLargestNontrivial.long_name,
      [&](const Row& r) { return on_orbit(r, r.orbit.largest_nontrivial); },
      kLargestNontrivial.description);
  jobs.column(
      "trivial_deviation", "1", kTrivialDeviation.long_name,
      [&](const Row& r) { return on_orbit(r, r.orbit.trivial_deviation); },
      kTrivialDeviation.description);
  for (std::size_t j = 0; j < table.symmetries.size(); ++j) {
    const std::string& name = table.symmetries[j];
    const Description shift = shift_description(name, table.symmetry_units[j], "orbit");
    jobs.column(
        "shift_" + name, shift.units, shift.long_name,
        [&](const Row& r) {
          return on_orbit(r, j < r.orbit.shifts.size() ? r.orbit.shifts[j] : nan);
        },
        shift.description);
    jobs.column(
        "drift_" + name, table.symmetry_units[j] + "/s", "drift rate of " + name,
        [&](const Row& r) {
          return on_orbit(r, j < r.orbit.shifts.size() ? r.orbit.shifts[j] / r.orbit.period : nan);
        },
        "shift_" + name + " / T: the exact drift rate");
  }

  // Multipliers along their own dimension, NaN beyond a job's count.
  const auto has = [](const Row& r, Eigen::Index i) {
    return r.orbit.converged() && i < r.orbit.multipliers.size();
  };
  jobs.per_entry("multiplier_real", "1", "Re of the Floquet multiplier",
                 [&](const Row& r, Eigen::Index i) {
                   return has(r, i) ? r.orbit.multipliers(i).real() : nan;
                 });
  jobs.per_entry("multiplier_imag", "1", "Im of the Floquet multiplier",
                 [&](const Row& r, Eigen::Index i) {
                   return has(r, i) ? r.orbit.multipliers(i).imag() : nan;
                 });
  jobs.per_entry(
      "multiplier_trivial", "1", kTrivialMultiplier.long_name,
      [&](const Row& r, Eigen::Index i) {
        return flag(has(r, i) && r.orbit.trivial[static_cast<std::size_t>(i)] != 0);
      },
      kTrivialMultiplier.description);

  // The recorded jobs' series over one period: /orbit/series/job_<i>, `time` and the model's
  // series (samples, width), as /series holds the transients'.
  bool any = false;
  for (const Row& r : table.jobs) any = any || !r.series.empty();
  if (any) {
    const Group series = create_group(h5, g, "series");
    for (const Row& r : table.jobs) {
      if (r.series.empty()) continue;
      JobSeries job(
          *this, series.get(), r.job, r.series_times,
          Description("s", "time on the orbit", "time on the orbit from its state x0, one period"));
      const hsize_t samples = r.series_times.size();
      for (const SeriesColumns& c : recorded_series) {
        const QuantitySpec& q = c.spec;
        std::vector<double> values;
        for (hsize_t k = 0; k < samples; ++k) {
          for (std::size_t col = 0; col < q.width; ++col) {
            values.push_back(r.series[k * series_row_width + c.offset + col]);
          }
        }
        const Description d(q.unit, label_of(q), q.doc + " (on the orbit)");
        if (q.width > 1) {
          job.columns(q.name, d, values, q.name + "_column", q.width, "column of " + q.name);
        } else {
          job.column(q.name, d, values);
        }
      }
    }
  }

  // The model's observables on the orbit (job_orbits.hpp), prefixed so that their names
  // never meet the group's own (a model's `period` beside the orbit's).
  for (std::size_t k = 0; k < table.observables.size(); ++k) {
    const Description d = on_orbit_description(descriptions, table.observables[k], "orbit");
    jobs.column(
        "observable_" + table.observables[k], d.units, d.long_name,
        [&](const Row& r) { return r.observables[k]; }, d.description);
  }
}

}  // namespace oddsweep
