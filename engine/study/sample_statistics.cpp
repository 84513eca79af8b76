// Statistics over a sampled design (sample_statistics.hpp gives the estimators and sources).
#include "sample_statistics.hpp"

#include "sample.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace oddsweep {

namespace {

double sample_std(std::span<const double> v) {
  double mean = 0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double squares = 0;
  for (double x : v) squares += (x - mean) * (x - mean);
  return std::sqrt(squares / static_cast<double>(v.size() - 1));
}

double sample_variance(std::span<const double> a, std::span<const double> b) {
  double mean = 0;
  for (double x : a) mean += x;
  for (double x : b) mean += x;
  const double n = static_cast<double>(a.size() + b.size());
  mean /= n;
  double squares = 0;
  for (double x : a) squares += (x - mean) * (x - mean);
  for (double x : b) squares += (x - mean) * (x - mean);
  return squares / (n - 1);
}

struct Indices {
  std::vector<double> first, total;
};

/// S_i and ST_i of the base points `take` (indices into the columns).
Indices estimate(const std::vector<std::vector<double>>& columns, std::size_t d,
                 std::span<const std::uint64_t> take, std::vector<double>& a,
                 std::vector<double>& b) {
  a.clear();
  b.clear();
  for (std::uint64_t n : take) {
    a.push_back(columns[0][n]);
    b.push_back(columns[1][n]);
  }
  const double v = sample_variance(a, b);
  double centre = 0;
  for (std::size_t k = 0; k < a.size(); ++k) centre += a[k] + b[k];
  centre /= static_cast<double>(2 * a.size());
  Indices out{std::vector<double>(d), std::vector<double>(d)};
  const double count = static_cast<double>(take.size());
  for (std::size_t i = 0; i < d; ++i) {
    const std::vector<double>& ab = columns[2 + i];
    double first = 0, total = 0;
    for (std::size_t k = 0; k < take.size(); ++k) {
      const std::uint64_t n = take[k];
      first += (b[k] - centre) * (ab[n] - a[k]);
      total += (a[k] - ab[n]) * (a[k] - ab[n]);
    }
    out.first[i] = v > 0 ? first / count / v : kNaN;
    out.total[i] = v > 0 ? total / (2 * count) / v : kNaN;
  }
  return out;
}

}  // namespace

double sorted_quantile(std::span<const double> sorted, double p) {
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const auto low = static_cast<std::size_t>(std::floor(h));
  if (low + 1 >= sorted.size()) return sorted.back();
  return sorted[low] + (h - static_cast<double>(low)) * (sorted[low + 1] - sorted[low]);
}

SummaryStatistics summarize(std::span<const double> values, std::span<const double> probabilities,
                            int bootstrap, std::uint64_t seed) {
  std::vector<double> finite;
  for (double v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  SummaryStatistics s;
  s.count = finite.size();
  if (finite.size() < 2) {
    s.mean = s.mean_se = s.std = s.std_se = kNaN;
    s.quantiles.assign(probabilities.size(), kNaN);
    s.quantiles_se.assign(probabilities.size(), kNaN);
    return s;
  }
  const double n = static_cast<double>(finite.size());
  double sum = 0;
  for (double v : finite) sum += v;
  s.mean = sum / n;
  s.std = sample_std(finite);
  s.mean_se = s.std / std::sqrt(n);
  std::vector<double> sorted = finite;
  std::sort(sorted.begin(), sorted.end());
  for (double p : probabilities) s.quantiles.push_back(sorted_quantile(sorted, p));

  // Bootstrap replicates of s and of every quantile: their standard deviations.
  const std::size_t q = probabilities.size();
  std::vector<std::vector<double>> replicates(q + 1, std::vector<double>(bootstrap));
  std::vector<double> resample(finite.size());
  for (int r = 0; r < bootstrap; ++r) {
    const std::uint64_t stream = splitmix64(seed, static_cast<std::uint64_t>(r));
    for (std::size_t j = 0; j < finite.size(); ++j) {
      resample[j] = finite[uniform_below(splitmix64(stream, j), finite.size())];
    }
    replicates[q][static_cast<std::size_t>(r)] = sample_std(resample);
    std::sort(resample.begin(), resample.end());
    for (std::size_t k = 0; k < q; ++k) {
      replicates[k][static_cast<std::size_t>(r)] = sorted_quantile(resample, probabilities[k]);
    }
  }
  const auto spread = [&](const std::vector<double>& v) {
    return v.size() >= 2 ? sample_std(v) : kNaN;
  };
  s.std_se = spread(replicates[q]);
  for (std::size_t k = 0; k < q; ++k) s.quantiles_se.push_back(spread(replicates[k]));
  return s;
}

SobolIndices sobol_indices(std::span<const double> y, std::size_t inputs, int bootstrap,
                           double confidence, std::uint64_t seed) {
  const std::size_t d = inputs;
  const std::size_t blocks = d + 2;
  const std::uint64_t base = y.size() / blocks;
  // columns[block][n]: the output of block `block` at base point n
  std::vector<std::vector<double>> columns(blocks, std::vector<double>(base));
  std::vector<std::uint64_t> usable;
  for (std::uint64_t n = 0; n < base; ++n) {
    bool finite = true;
    for (std::size_t k = 0; k < blocks; ++k) {
      columns[k][n] = y[n * blocks + k];
      finite = finite && std::isfinite(columns[k][n]);
    }
    if (finite) usable.push_back(n);
  }
  SobolIndices out;
  out.count = usable.size();
  const std::vector<double> nan(d, kNaN);
  out.first = out.first_low = out.first_high = out.total = out.total_low = out.total_high = nan;
  out.variance = kNaN;
  if (usable.size() < 2) return out;

  std::vector<double> a, b;
  const Indices point = estimate(columns, d, usable, a, b);
  out.first = point.first;
  out.total = point.total;
  out.variance = sample_variance(a, b);

  std::vector<std::vector<double>> first(d), total(d);
  std::vector<std::uint64_t> take(usable.size());
  for (int r = 0; r < bootstrap; ++r) {
    const std::uint64_t stream = splitmix64(seed, static_cast<std::uint64_t>(r));
    for (std::size_t k = 0; k < usable.size(); ++k) {
      take[k] = usable[uniform_below(splitmix64(stream, k), usable.size())];
    }
    const Indices replicate = estimate(columns, d, take, a, b);
    for (std::size_t i = 0; i < d; ++i) {
      if (std::isfinite(replicate.first[i])) first[i].push_back(replicate.first[i]);
      if (std::isfinite(replicate.total[i])) total[i].push_back(replicate.total[i]);
    }
  }
  const double low = (1 - confidence) / 2, high = (1 + confidence) / 2;
  for (std::size_t i = 0; i < d; ++i) {
    for (auto* v : {&first[i], &total[i]}) std::sort(v->begin(), v->end());
    if (!first[i].empty()) {
      out.first_low[i] = sorted_quantile(first[i], low);
      out.first_high[i] = sorted_quantile(first[i], high);
    }
    if (!total[i].empty()) {
      out.total_low[i] = sorted_quantile(total[i], low);
      out.total_high[i] = sorted_quantile(total[i], high);
    }
  }
  return out;
}

}  // namespace oddsweep
