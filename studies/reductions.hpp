// Reductions of a late-time window of samples to observables, shared by the observers of the
// odd block (odd_block.cpp), the odd wheel (hexagon_wheel.cpp), the climbing wheel
// (climbing_wheel.cpp) and the ring's impact (ring_impact.cpp).
//
// A window is a time-ordered sequence of samples s_0 .. s_{n-1} (a struct with the sample
// time `t` and one double per sampled quantity); a quantity is named by a pointer to its
// member. With f_k = s_k.*field:
//
//   time_average   (1 / (t_{n-1} - t_0)) sum_k (t_k - t_{k-1}) (f_k + f_{k-1}) / 2, the
//                  trapezoidal average over the window's time span (f_0 for a single sample);
//                  exact for a quantity linear between samples, whatever their spacing
//   sample_mean    (1/n) sum_k f_k: the time average for samples taken every sample_dt, where
//                  the window's ends carry the same weight as any other sample
//   extremes       (min_k f_k, max_k f_k)
//   slope          the least-squares slope of f_k against t_k: a rate that the window's
//                  fluctuations (a bouncing wheel's height) bias less than the difference of
//                  its end samples, and the exact rate of a quantity linear in t (and, on
//                  samples symmetric about the window's middle, the mean rate of a quadratic)
//   batch_means_error  the standard error of an estimate over the window by batch means:
//                  the window cut into B consecutive batches of equal sample count, the
//                  estimate r_b on each, and s_r / sqrt(B) with s_r the batches' sample
//                  standard deviation; batches longer than the motion's correlation time (a
//                  wheel's roll over one face) make the r_b nearly independent, and their mean
//                  is the window's estimate up to the batches' end effects
//   slope_error    batch_means_error of the slope
//
// and the regime codes and the rotation sense that both models report.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <limits>
#include <utility>

namespace oddsweep::studies {

/// Codes of the `regime` observable: at rest, on a limit cycle, or not settled by t_end
/// (each model's file comment gives its rules).
enum Regime { rest = 0, limit_cycle = 1, transient = 2 };

/// Trapezoidal time average of `field` over the non-empty samples [begin, end) (file
/// comment); the sample times must increase.
template <class Iterator, class Sample>
double time_average(Iterator begin, Iterator end, double Sample::*field) {
  if (std::next(begin) == end) return (*begin).*field;
  double integral = 0.0;
  for (Iterator k = std::next(begin), previous = begin; k != end; previous = k++) {
    integral += 0.5 * (k->t - previous->t) * ((*k).*field + (*previous).*field);
  }
  return integral / (std::prev(end)->t - begin->t);
}

/// Trapezoidal time average of `field` over a non-empty window (file comment).
template <class Samples, class Sample>
double time_average(const Samples& samples, double Sample::*field) {
  return time_average(samples.begin(), samples.end(), field);
}

/// Arithmetic mean of `field` over a non-empty window (file comment).
template <class Samples, class Sample>
double sample_mean(const Samples& samples, double Sample::*field) {
  double sum = 0.0;
  for (const Sample& s : samples) sum += s.*field;
  return sum / static_cast<double>(samples.size());
}

/// (smallest, largest) value of `field` over a non-empty window.
template <class Samples, class Sample>
std::pair<double, double> extremes(const Samples& samples, double Sample::*field) {
  const auto [low, high] = std::minmax_element(
      samples.begin(), samples.end(),
      [field](const Sample& p, const Sample& q) { return p.*field < q.*field; });
  return {(*low).*field, (*high).*field};
}

/// Least-squares slope of `field` against the sample time over the >= 2 samples [begin, end).
template <class Iterator, class Sample>
double slope(Iterator begin, Iterator end, double Sample::*field) {
  const double n = static_cast<double>(std::distance(begin, end));
  double mean_t = 0.0, mean_f = 0.0;
  for (Iterator s = begin; s != end; ++s) mean_t += s->t, mean_f += (*s).*field;
  mean_t /= n;
  mean_f /= n;
  double covariance = 0.0, variance = 0.0;
  for (Iterator s = begin; s != end; ++s) {
    covariance += (s->t - mean_t) * ((*s).*field - mean_f);
    variance += (s->t - mean_t) * (s->t - mean_t);
  }
  return covariance / variance;
}

/// Least-squares slope of `field` against the sample time over a window of >= 2 samples.
template <class Samples, class Sample>
double slope(const Samples& samples, double Sample::*field) {
  return slope(samples.begin(), samples.end(), field);
}

/// Batch-means standard error (file comment) of the estimate `estimate(begin, end)` over a
/// window's samples, with `batches` >= 2 batches; NaN when a batch would hold fewer than 2
/// samples. The remainder of the division is dropped from the window's start.
template <class Samples, class Estimate>
double batch_means_error(const Samples& samples, std::size_t batches, Estimate estimate) {
  const std::size_t per = batches > 0 ? samples.size() / batches : 0;
  if (batches < 2 || per < 2) return std::numeric_limits<double>::quiet_NaN();
  auto begin = samples.begin() + static_cast<std::ptrdiff_t>(samples.size() - per * batches);
  double sum = 0.0, squares = 0.0;
  for (std::size_t b = 0; b < batches; ++b, begin += static_cast<std::ptrdiff_t>(per)) {
    const double value = estimate(begin, begin + static_cast<std::ptrdiff_t>(per));
    sum += value;
    squares += value * value;
  }
  const double count = static_cast<double>(batches), mean = sum / count;
  const double variance = std::max(0.0, (squares - count * mean * mean) / (count - 1.0));
  return std::sqrt(variance / count);
}

/// Batch-means standard error of slope() with `batches` >= 2 batches (file comment).
template <class Samples, class Sample>
double slope_error(const Samples& samples, double Sample::*field, std::size_t batches) {
  return batch_means_error(samples, batches,
                           [field](auto begin, auto end) { return slope(begin, end, field); });
}

/// The rotation sense of an angular velocity: +1 counter-clockwise, -1 clockwise, 0 if zero.
inline double rotation_sign(double angular_velocity) {
  return static_cast<double>((angular_velocity > 0) - (angular_velocity < 0));
}

}  // namespace oddsweep::studies
