// The `sample` dimension of a sampling study's per-job datasets and the /sensitivity group
// (layout: ResultWriter::write_sensitivity in store.hpp).
#include "writer_impl.hpp"

#include "hdf5_datasets.hpp"
#include "plan.hpp"
#include "sample.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace oddsweep {

namespace {

std::string law_text(const Distribution& d) {
  std::string text = distribution_name(d.kind);
  for (std::size_t i = 0; i < d.parameters.size(); ++i) {
    text += (i == 0 ? " [" : ", ") + format_number(d.parameters[i]);
  }
  return text + "]";
}

}  // namespace

void ResultWriter::Impl::write_sample_coordinates(const Study& study, const Plan& plan,
                                                  std::vector<Dataset>& scales,
                                                  std::string& coordinates) {
  const hid_t root = file.get();
  const SampleSpec& spec = *study.sample;
  const SampleDesign& design = *plan.sample();
  const bool saltelli = spec.design == SampleDesignKind::saltelli;
  attribute_text(h5, root, "sample_method", sample_method_name(spec.method));
  attribute_text(h5, root, "sample_design", saltelli ? "saltelli" : "plain");
  attribute_number<std::int64_t>(h5, root, "sample_size", static_cast<std::int64_t>(spec.size));
  attribute_number<std::int64_t>(h5, root, "sample_seed", static_cast<std::int64_t>(spec.seed));
  std::vector<std::string> names;
  for (const UncertainInput& input : spec.inputs) names.push_back(input.name);
  attribute_text(h5, root, "sample_inputs", join(names));
  const auto drawn_description = [&](const UncertainInput& input) {
    auto [units, long_name, doc] = symbol_description(descriptions, input.name);
    return Description{units, long_name.empty() ? "drawn " + input.name : long_name};
  };
  const Description block_description{"1", "matrix of the Saltelli design",
                                      "0 = A, 1 = B, 1 + i = AB^i (A with input i from B)"};
  const Description base_description{"1", "base point n of the Saltelli design"};
  if (saltelli) {
    names.push_back("sample_block");
    names.push_back("sample_base");
  }
  if (shard.count > 1) {
    // A shard's rows along `job`: each row's sample point (job mod S, the sample fastest) and
    // its drawn inputs, so that the shard read alone shows what each row ran with.
    std::vector<RowCoordinate> columns{
        {"sample", H5T_STD_I64LE, {"1", "sample point of the design"}}};
    for (const UncertainInput& input : spec.inputs) {
      columns.push_back({input.name, H5T_IEEE_F64LE, drawn_description(input)});
    }
    if (saltelli) {
      columns.push_back({"sample_block", H5T_STD_I32LE, block_description});
      columns.push_back({"sample_base", H5T_STD_I64LE, base_description});
    }
    const std::vector<Dataset> written = write_row_coordinates(
        columns, scales.front(), [&](std::uint64_t job, std::span<double> values) {
          const std::uint64_t s = job % design.size();
          values[0] = static_cast<double>(s);
          const std::span<const double> point = design.point(s);
          std::copy(point.begin(), point.end(), values.begin() + 1);
          if (saltelli) {
            values[1 + point.size()] = design.block(s);
            values[2 + point.size()] = static_cast<double>(design.base(s));
          }
        });
    for (std::size_t i = 0; i < spec.inputs.size(); ++i) {
      attribute_text(h5, written[1 + i].get(), "distribution",
                     law_text(spec.inputs[i].distribution));
    }
    names.insert(names.begin(), "sample");
  } else {
    scales.push_back(create_index_scale(h5, root, "sample", design.size()));
    describe(h5, scales.back().get(), "1", "sample point of the design");
    for (std::size_t i = 0; i < spec.inputs.size(); ++i) {
      const UncertainInput& input = spec.inputs[i];
      const std::vector<double> values = design.input_values(i);
      const std::array<hsize_t, 1> dims{values.size()};
      Dataset drawn = create_dataset(h5, root, input.name, H5T_IEEE_F64LE, dims, true);
      write_all(h5, drawn, H5T_NATIVE_DOUBLE, values.data(), input.name);
      describe(h5, drawn.get(), drawn_description(input));
      attribute_text(h5, drawn.get(), "distribution", law_text(input.distribution));
      attach(h5, drawn, scales.back(), 0, input.name);
    }
    if (saltelli) {
      // Which matrix of the design each point belongs to, and its base point (sample.hpp).
      std::vector<std::int32_t> blocks(design.size());
      std::vector<std::int64_t> bases(design.size());
      for (std::uint64_t s = 0; s < design.size(); ++s) {
        blocks[s] = design.block(s);
        bases[s] = static_cast<std::int64_t>(design.base(s));
      }
      const std::array<hsize_t, 1> dims{design.size()};
      const std::span<const Dataset> along(&scales.back(), 1);
      write_described(h5, root, "sample_block", string_type.get(), dims, along,
                      block_description.units, block_description.long_name, blocks, true,
                      block_description.description);
      write_described(h5, root, "sample_base", string_type.get(), dims, along,
                      base_description.units, base_description.long_name, bases, true);
    }
  }
  for (const std::string& name : names) {
    coordinates += (coordinates.empty() ? "" : " ") + name;
  }
}

void ResultWriter::Impl::write_sensitivity(const std::vector<SensitivityOutput>& outputs,
                                           const Study& study) {
  check_first_write("sensitivity");
  const SampleSpec& spec = *study.sample;
  const Group group = create_group(h5, file.get(), "sensitivity");
  const hid_t g = group.get();
  const bool saltelli = spec.design == SampleDesignKind::saltelli;
  attribute_text(h5, g, "method", sample_method_name(spec.method));
  attribute_text(h5, g, "design", saltelli ? "saltelli" : "plain");
  attribute_number<std::int64_t>(h5, g, "size", static_cast<std::int64_t>(spec.size));
  attribute_number<std::int64_t>(h5, g, "seed", static_cast<std::int64_t>(spec.seed));
  std::vector<std::string> names, laws;
  for (const UncertainInput& input : spec.inputs) {
    names.push_back(input.name);
    laws.push_back(input.name + " " + law_text(input.distribution));
  }
  attribute_text(h5, g, "inputs", join(names));
  std::string distributions;
  for (const auto& law : laws) distributions += (distributions.empty() ? "" : "; ") + law;
  attribute_text(h5, g, "distributions", distributions);
  attribute_array<double>(h5, g, "quantiles", spec.quantiles);
  attribute_number<std::int64_t>(h5, g, "bootstrap", spec.bootstrap);
  attribute_number(h5, g, "confidence", spec.confidence);
  attribute_text(h5, g, "estimators",
                 "mean and std of the finite values (std_se, quantile_se: bootstrap standard "
                 "deviations, Efron & Tibshirani 1993); quantiles of type 7 (Hyndman & Fan "
                 "1996); S1: Saltelli et al. 2010; ST: Jansen 1999; intervals: bootstrap "
                 "percentiles over base points (Archer, Saltelli & Sobol' 1997)");

  for (const SensitivityOutput& output : outputs) {
    const Group sub = create_group(h5, g, output.name);
    const hid_t o = sub.get();
    std::vector<Dataset> scales;
    std::vector<hsize_t> dims;
    if (output.axes.empty()) {
      scales.push_back(create_index_scale(h5, o, "point", 1));
      describe(h5, scales.back().get(), "1", "the single grid point");
      dims.push_back(1);
    }
    for (const Axis& axis : output.axes) {
      scales.push_back(create_scale(h5, o, axis.name, axis.values, false));
      const auto [units, long_name, doc] = symbol_description(descriptions, axis.name);
      describe(h5, scales.back().get(), units, long_name);
      dims.push_back(axis.values.size());
    }
    const std::size_t points = output.summary.size();
    if (element_count(dims) != points) {
      h5.reject("the statistics of '" + output.name + "' have " + std::to_string(points) +
                    " points for axes of " + std::to_string(element_count(dims)),
                "this is a bug in the sensitivity stage");
    }
    // Labels name the statistic (the group names the output); descriptions name both.
    const auto put = [&](const std::string& name, const std::string& units,
                         const std::string& long_name, auto values, std::span<const Dataset> on,
                         std::span<const hsize_t> extent, const std::string& description = {}) {
      write_described(h5, o, name, string_type.get(), extent, on, units, long_name, values, false,
                      description);
    };
    const auto per_point = [&](auto value_of) { return values_of(output.summary, value_of); };
    const std::string& u = output.units;
    put("count", "1", "finite values used",
        per_point([](const SummaryStatistics& s) { return static_cast<std::int64_t>(s.count); }),
        scales, dims, "finite values of " + output.name + " the moments and quantiles use");
    put("mean", u, "mean", per_point([](const auto& s) { return s.mean; }), scales, dims,
        "mean of " + output.name + " over its finite values");
    put("mean_se", u, "standard error of the mean",
        per_point([](const auto& s) { return s.mean_se; }), scales, dims);
    put("std", u, "standard deviation", per_point([](const auto& s) { return s.std; }), scales,
        dims, "standard deviation of " + output.name + " over its finite values");
    put("std_se", u, "bootstrap standard error of std",
        per_point([](const auto& s) { return s.std_se; }), scales, dims);

    // Over (axes..., quantile) and (axes..., input): the last dimension on its own scale.
    std::vector<hsize_t> quantile_dims = dims;
    quantile_dims.push_back(spec.quantiles.size());
    Dataset probability = create_scale(h5, o, "probability", spec.quantiles, false);
    describe(h5, probability.get(), "1", "probability of the quantile");
    std::vector<double> q, q_se;
    for (const auto& s : output.summary) {
      q.insert(q.end(), s.quantiles.begin(), s.quantiles.end());
      q_se.insert(q_se.end(), s.quantiles_se.begin(), s.quantiles_se.end());
    }
    const auto attach_all = [&](const std::string& name, hid_t last_scale, std::size_t rank) {
      Dataset dataset{h5.id(H5Dopen2(o, name.c_str(), H5P_DEFAULT), "open '" + name + "'")};
      for (std::size_t d = 0; d + 1 < rank; ++d) {
        attach(h5, dataset, scales[d], static_cast<unsigned>(d), name);
      }
      h5.ok(H5DSattach_scale(dataset.get(), last_scale, static_cast<unsigned>(rank - 1)),
            "attach the last dimension of '" + name + "'");
    };
    const auto put_extended = [&](const std::string& name, const std::string& units,
                                  const std::string& long_name, const std::vector<double>& values,
                                  std::span<const hsize_t> extent, hid_t last_scale,
                                  const std::string& description = {}) {
      write_described(h5, o, name, string_type.get(), extent, std::span<const Dataset>{}, units,
                      long_name, values, false, description);
      attach_all(name, last_scale, extent.size());
    };
    put_extended("quantile", u, "quantile", q, quantile_dims, probability.get(),
                 "quantile of " + output.name + " (type 7) at each probability");
    put_extended("quantile_se", u, "bootstrap standard error of the quantile", q_se, quantile_dims,
                 probability.get());
    if (!saltelli) continue;

    Dataset input = create_index_scale(h5, o, "input", spec.inputs.size());
    describe(h5, input.get(), "1", "uncertain input (input_name)");
    const std::array<hsize_t, 1> input_dims{spec.inputs.size()};
    write_described(h5, o, "input_name", string_type.get(), input_dims,
                    std::span<const Dataset>(&input, 1), "1", "the input's symbol", names, false);
    std::vector<hsize_t> index_dims = dims;
    index_dims.push_back(spec.inputs.size());
    put("variance", u.empty() || u == "1" ? "1" : "(" + u + ")^2", "variance V of the indices",
        values_of(output.indices, [](const SobolIndices& s) { return s.variance; }), scales, dims,
        "variance of " + output.name + " over the A and B points of the base points used");
    const auto indices = [&](std::vector<double> SobolIndices::*member) {
      std::vector<double> values;
      for (const SobolIndices& s : output.indices) {
        values.insert(values.end(), (s.*member).begin(), (s.*member).end());
      }
      return values;
    };
    const std::string interval = std::to_string(static_cast<int>(spec.confidence * 100 + 0.5));
    const struct {
      const char* name;
      std::vector<double> SobolIndices::*member;
      std::string long_name;
    } columns[] = {
        {"S1", &SobolIndices::first, "first-order Sobol' index"},
        {"S1_low", &SobolIndices::first_low, "lower end of the " + interval + "% interval of S1"},
        {"S1_high", &SobolIndices::first_high, "upper end of the " + interval + "% interval of S1"},
        {"ST", &SobolIndices::total, "total Sobol' index"},
        {"ST_low", &SobolIndices::total_low, "lower end of the " + interval + "% interval of ST"},
        {"ST_high", &SobolIndices::total_high, "upper end of the " + interval + "% interval of ST"},
    };
    for (const auto& column : columns) {
      put_extended(column.name, "1", column.long_name, indices(column.member), index_dims,
                   input.get());
      Dataset dataset{h5.id(H5Dopen2(o, column.name, H5P_DEFAULT), "open a dataset")};
      attribute_text(h5, dataset.get(), "coordinates", "input_name");
    }
  }
}

}  // namespace oddsweep
