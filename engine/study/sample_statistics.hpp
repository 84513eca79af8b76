// Statistics of an output over a sampled design (the /sensitivity group, configs/README.md).
//
// Moments and quantiles of the values y_1..y_n (the finite ones; a failed job has none):
//
//   mean   ybar = (1/n) sum y_j,               standard error s / sqrt(n)
//   std    s = sqrt(sum (y_j - ybar)^2 / (n - 1))
//   q(p)   Hyndman & Fan (1996) type 7 (numpy's default): h = (n - 1) p, q = y_(floor h) +
//          (h - floor h) (y_(floor h + 1) - y_(floor h)) over the sorted values
//
// with the standard errors of s and q(p) the standard deviations of their bootstrap
// replicates (Efron & Tibshirani 1993, ch. 6). These are the errors of independent draws:
// for a Latin hypercube or a scrambled low-discrepancy design they are upper estimates (the
// variance of a scrambled net's mean is below that of independent draws, Owen 1997).
//
// Sobol' indices of a Saltelli design (sample.hpp) of N base points, f_A, f_B and f_AB^i the
// outputs at A_n, B_n and AB^i_n, V the sample variance of the 2N values f_A, f_B:
//
//   first order  S_i  = (1/N) sum_n (f_B - m) (f_AB^i - f_A) / V   (Saltelli et al. 2010, b)
//   total        ST_i = (1/2N) sum_n (f_A - f_AB^i)^2 / V       (Jansen 1999; eq. f there)
//
// over the base points whose d + 2 outputs are all finite, with f_B centred on the mean of the
// f_A and f_B values: the index is the same for f + c, but without the centring the sum holds
// c (1/N) sum (f_AB^i - f_A), whose noise grows with |E f| / sqrt(V) (a threshold of mean
// 80 standard deviations made the bootstrap intervals 100 wide; Saltelli et al. 2010, sec. 4,
// subtract the mean for the same reason). Their intervals are bootstrap
// percentile intervals: base points drawn with replacement (Archer, Saltelli & Sobol' 1997),
// each replicate's indices from its own V, the (1 - c)/2 and (1 + c)/2 quantiles (type 7) of
// the replicates for confidence c. The bootstrap draws come from SplitMix64 seeded from the
// study's seed and the output's position: the same for every run of the study.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace oddsweep {

struct SummaryStatistics {
  std::uint64_t count = 0;  ///< finite values used
  double mean = 0, mean_se = 0, std = 0, std_se = 0;
  std::vector<double> quantiles, quantiles_se;  ///< at the probabilities asked for
};

struct SobolIndices {
  std::uint64_t count = 0;  ///< base points used (every output of the point finite)
  double variance = 0;      ///< V
  std::vector<double> first, first_low, first_high;  ///< per input
  std::vector<double> total, total_low, total_high;
};

/// Type-7 quantile of values sorted ascending (non-empty).
double sorted_quantile(std::span<const double> sorted, double p);

/// The statistics of the finite ones among `values`; NaN everywhere when fewer than two.
SummaryStatistics summarize(std::span<const double> values, std::span<const double> probabilities,
                            int bootstrap, std::uint64_t seed);

/// The indices of a Saltelli design's outputs `y` (N (d + 2) values, sample point order) over
/// `inputs` = d inputs; NaN where fewer than two base points are usable or V = 0.
SobolIndices sobol_indices(std::span<const double> y, std::size_t inputs, int bootstrap,
                           double confidence, std::uint64_t seed);

}  // namespace oddsweep
