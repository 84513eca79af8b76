// Reductions of a late-time window of samples to observables, shared by the observers of the
// odd block (odd_block.cpp), the odd wheel (hexagon_wheel.cpp) and the climbing wheel
// (climbing_wheel.cpp).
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
//
// and the regime codes and the rotation sense that both models report.
#pragma once

#include <algorithm>
#include <cstddef>
#include <utility>

namespace oddsweep::studies {

/// Codes of the `regime` observable: at rest, on a limit cycle, or not settled by t_end
/// (each model's file comment gives its rules).
enum Regime { rest = 0, limit_cycle = 1, transient = 2 };

/// Trapezoidal time average of `field` over a non-empty window (file comment); the sample
/// times must increase.
template <class Samples, class Sample>
double time_average(const Samples& samples, double Sample::*field) {
  if (samples.size() == 1) return samples.front().*field;
  double integral = 0.0;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    integral +=
        0.5 * (samples[k].t - samples[k - 1].t) * (samples[k].*field + samples[k - 1].*field);
  }
  return integral / (samples.back().t - samples.front().t);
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

/// Least-squares slope of `field` against the sample time over a window of >= 2 samples.
template <class Samples, class Sample>
double slope(const Samples& samples, double Sample::*field) {
  const double n = static_cast<double>(samples.size());
  double mean_t = 0.0, mean_f = 0.0;
  for (const Sample& s : samples) mean_t += s.t, mean_f += s.*field;
  mean_t /= n;
  mean_f /= n;
  double covariance = 0.0, variance = 0.0;
  for (const Sample& s : samples) {
    covariance += (s.t - mean_t) * (s.*field - mean_f);
    variance += (s.t - mean_t) * (s.t - mean_t);
  }
  return covariance / variance;
}

/// The rotation sense of an angular velocity: +1 counter-clockwise, -1 clockwise, 0 if zero.
inline double rotation_sign(double angular_velocity) {
  return static_cast<double>((angular_velocity > 0) - (angular_velocity < 0));
}

}  // namespace oddsweep::studies
