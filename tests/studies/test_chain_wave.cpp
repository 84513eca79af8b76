// Eq. (4) integrated in time (studies/chain_wave.cpp) against the dispersion relation Eq. (M12)
// (continuum.cpp), derived independently of the integration:
//   travelling   the dominant branch alone grows at omega_0 Im omega~_+ and turns (S1, S2) at
//                -sgn(kappa_a) omega_0 Re omega~_+ (phase velocity Re omega / q), below, at and
//                above the threshold, both signs of kappa_a, by both estimators;
//   the inset    from the paper's second harmonic (both branches), the recorded (S1, S2) is the
//                closed form Z(t) = (A0/2)(e^{-i omega_+ t} + e^{-i omega_- t}) at every
//                sample, and the estimators are those of that Z(t) on the same samples;
//   the jump     near kappa_a = 0 the unweighted phase rate is the dominant mode's (-+ about
//                4.1 rad/s, the theory line's jump) while the ratio of averages is O(kappa_a);
//   mirror       kappa_a -> -kappa_a: phase rates odd, growth even.
#include "chain_wave.hpp"
#include "continuum.hpp"
#include "integrate.hpp"
#include "model_run.hpp"
#include "registry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

namespace oddsweep::studies {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::complex<double> kI{0.0, 1.0};

struct WaveRun {
  RunResult result;
  double value(const char* name) const {
    const int index = chain_wave_info().observable_index(name);
    EXPECT_GE(index, 0) << name;
    return result.observables[static_cast<std::size_t>(index)];
  }
};

WaveRun run(double kappa_a, bool travelling, bool record = false) {
  const ModelInfo info = chain_wave_info();
  const std::unique_ptr<Model> model = info.create(test_support::with_overrides(
      info, {{"kappa_a", kappa_a}, {"travelling", travelling ? 1.0 : 0.0}}));
  Integrator integrator(info.integrator);
  WaveRun r{integrator.run(*model, info, record)};
  EXPECT_EQ(r.result.status, JobStatus::ok) << r.result.message;
  return r;
}

continuum::Chain chain(double kappa_a) {
  continuum::Chain c;
  c.kappa_a = kappa_a;
  return c;
}

TEST(ChainWave, ATravellingWaveGrowsAndTurnsAsTheDispersionRelationSays) {
  for (double kappa_a : {-22e-3, -9.9e-3, 4.4e-3, 8.8307e-3, 9.9e-3, 22e-3}) {
    const continuum::Chain c = chain(kappa_a);
    const double omega_0 = continuum::frequency_scale(c);
    const double q = continuum::bifurcation_wavenumber(continuum::odd_stiffness_tilde(c));
    const std::complex<double> w =
        continuum::dispersion(q, continuum::odd_stiffness_tilde(c), continuum::damping_tilde(c))
            .plus;
    const WaveRun r = run(kappa_a, true);
    const double s = kappa_a > 0 ? 1.0 : -1.0;
    EXPECT_NEAR(r.value("growth_rate"), omega_0 * w.imag(), 1e-7) << kappa_a;
    EXPECT_NEAR(r.value("phase_rate"), -s * omega_0 * w.real(), 1e-7) << kappa_a;
    EXPECT_NEAR(r.value("unweighted_phase_rate"), -s * omega_0 * w.real(), 1e-7) << kappa_a;
    // phase velocity Re omega / q along the travel, L = N a
    const double velocity = omega_0 * w.real() / (q / (c.N * c.a));
    EXPECT_NEAR(r.value("phase_velocity"), velocity, 1e-8) << kappa_a;
    EXPECT_NEAR(r.value("phase_velocity"), r.value("dominant_phase_velocity"), 1e-8);
    EXPECT_NEAR(r.value("growth_rate"), r.value("dominant_growth_rate"), 1e-7);
  }
}

TEST(ChainWave, TheInsetIsTheClosedFormSolutionOfTheTwoBranches) {
  for (double kappa_a : {9.9e-3, 1.1e-3}) {
    const continuum::Chain c = chain(kappa_a);
    const double omega_0 = continuum::frequency_scale(c);
    const continuum::Branches w = continuum::dispersion(4 * kPi, continuum::odd_stiffness_tilde(c),
                                                        continuum::damping_tilde(c));
    const std::complex<double> wp = omega_0 * w.plus, wm = omega_0 * w.minus;
    const double A0 = 0.05;  // the model's default amplitude
    const auto Z = [&](double t) {
      return 0.5 * A0 * (std::exp(-kI * wp * t) + std::exp(-kI * wm * t));
    };
    const auto dZ = [&](double t) {
      return 0.5 * A0 * (-kI * wp * std::exp(-kI * wp * t) - kI * wm * std::exp(-kI * wm * t));
    };
    const WaveRun r = run(kappa_a, false, true);
    const std::size_t width = 2 + 48;
    ASSERT_EQ(r.result.series.size(), r.result.series_times.size() * width);
    double worst = 0;
    for (std::size_t k = 0; k < r.result.series_times.size(); ++k) {
      const std::complex<double> recorded(r.result.series[k * width],
                                          r.result.series[k * width + 1]);
      worst = std::max(worst, std::abs(recorded - Z(r.result.series_times[k])));
    }
    EXPECT_LT(worst, 1e-7 * A0) << kappa_a;
    // The estimators of the exact Z(t) at the observer's samples (t = 0, 0.01, ..., 2 s).
    const double dt = chain_wave_info().integrator.sample_dt;
    const double t_end = chain_wave_info().integrator.t_end;
    const int samples = static_cast<int>(std::lround(t_end / dt));
    double circulation = 0, squares = 0, turned = 0;
    for (int k = 0; k < samples; ++k) {
      const double t0 = k * dt, t1 = (k + 1) * dt;
      const auto circ = [&](double t) { return (std::conj(Z(t)) * dZ(t)).imag(); };
      circulation += 0.5 * dt * (circ(t0) + circ(t1));
      squares += 0.5 * dt * (std::norm(Z(t0)) + std::norm(Z(t1)));
      turned += std::remainder(std::arg(Z(t1)) - std::arg(Z(t0)), 2 * kPi);
    }
    EXPECT_NEAR(r.value("phase_rate"), circulation / squares, 1e-6) << kappa_a;
    EXPECT_NEAR(r.value("unweighted_phase_rate"), turned / t_end, 1e-6) << kappa_a;
    EXPECT_NEAR(r.value("growth_rate"), std::log(std::abs(Z(t_end)) / std::abs(Z(0))) / t_end, 1e-6)
        << kappa_a;
  }
}

TEST(ChainWave, NearZeroTheUnweightedRateJumpsAndTheRatioOfAveragesDoesNot) {
  const WaveRun plus = run(1.1e-3, false), minus = run(-1.1e-3, false);
  const double dominant = plus.value("dominant_phase_rate");  // the theory line: -4.1107 rad/s
  EXPECT_NEAR(dominant, -4.1107, 1e-4);
  // the winding rate of the sum is the dominant wave's, to the partner's wobble over 2 s
  EXPECT_NEAR(plus.value("unweighted_phase_rate") / dominant, 1.0, 0.05);
  // the energy-weighted rate is a small fraction of it, O(kappa_a)
  EXPECT_LT(std::abs(plus.value("phase_rate")), 0.2 * std::abs(dominant));
  const WaveRun twice = run(2.2e-3, false);
  EXPECT_NEAR(twice.value("phase_rate") / plus.value("phase_rate"), 2.0, 0.1);
  // mirror images
  EXPECT_NEAR(minus.value("phase_rate"), -plus.value("phase_rate"), 1e-9);
  EXPECT_NEAR(minus.value("unweighted_phase_rate"), -plus.value("unweighted_phase_rate"), 1e-9);
  EXPECT_NEAR(minus.value("growth_rate"), plus.value("growth_rate"), 1e-9);
  // at kappa_a = 0 the two branches are mirror images: a standing wave, no rotation
  EXPECT_NEAR(run(0.0, false).value("phase_rate"), 0.0, 1e-12);
}

}  // namespace
}  // namespace oddsweep::studies
