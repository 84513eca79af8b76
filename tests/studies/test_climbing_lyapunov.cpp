// The climbing wheel's largest Lyapunov exponent, return map and speed
// (configs/climbing_wheel_lyapunov.yaml; engine/orbit/lyapunov.hpp) where the answer is known:
// on the level at kappa_a = 0.06 the rolling gait is a stable relative periodic orbit
// (configs/climbing_wheel_orbit.yaml, tests/studies/test_climbing_orbit.cpp: one face per
// T = 0.7643 s, largest nontrivial Floquet multiplier 0.603, speed s / T = 119.36 mm/s). On a
// run shortened to 10 s after a 10 s transient (the config's 300 s cost a minute and a half of
// CPU): the largest nontrivial exponent (time shift and translation projected out) is
// negative at 95% and within 3 standard errors of ln 0.603 / T; the drift rate's 95% interval
// holds the orbit's speed; the return map of S2 falling through 0 is a finite set, 4 crossings
// per 3 faces (the section is not invariant under the roll G, which turns (S1, S2)): the
// return times repeat every 4 crossings (to 1e-2 s, settling still), which add up to 3 T.
#include "climbing_wheel.hpp"
#include "job_lyapunov.hpp"
#include "model_run.hpp"
#include "evaluate.hpp"
#include "plan.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace oddsweep::studies {
namespace {

TEST(ClimbingLyapunov, LevelRollingOrbitIsStableWithTheOrbitsSpeedAndAFiniteReturnMap) {
  const ModelRegistry models = test_support::all_models();
  Study study = parse_study(test_support::config_path("climbing_wheel_lyapunov.yaml"), models);
  ASSERT_TRUE(study.lyapunov.has_value());
  study.lyapunov->transient = 10;
  study.lyapunov->duration = 10;
  study.lyapunov->batches = 5;
  const ModelInfo& info = models.find("climbing_wheel");
  const Plan plan(study, info);
  ASSERT_EQ(plan.axis_values(0).front(), 0.0);  // the level
  Evaluator evaluator(study, info);
  const Lyapunov l = job_lyapunov(study, info, *evaluator.build(plan.axis_values(0)));
  ASSERT_TRUE(l.ok) << l.reason;
  const double period = 0.7643, floquet = std::log(0.603) / period;  // -0.661 1/s
  EXPECT_LT(l.exponent.upper, 0);
  EXPECT_NEAR(l.exponent.mean, floquet, 3 * l.exponent.standard_error);
  EXPECT_LT(l.rate.lower, 0.11936);
  EXPECT_GT(l.rate.upper, 0.11936);
  EXPECT_NEAR(l.rate.mean, 0.11936, 2e-3);
  ASSERT_GE(l.crossing_times.size(), 12u);
  std::vector<double> returns;
  for (std::size_t c = 1; c < l.crossing_times.size(); ++c) {
    returns.push_back(l.crossing_times[c] - l.crossing_times[c - 1]);
  }
  double spread = 0;
  for (std::size_t c = 0; c + 1 < returns.size(); ++c) {
    spread = std::max(spread, std::abs(returns[c + 1] - returns[c]));
  }
  EXPECT_GT(spread, 0.05);  // not one point: four
  for (std::size_t c = 4; c < returns.size(); ++c) {
    EXPECT_NEAR(returns[c], returns[c - 4], 1e-2);  // neighbours differ by 0.06 .. 0.23 s
  }
  EXPECT_NEAR(returns[0] + returns[1] + returns[2] + returns[3], 3 * period, 1e-2);
}

}  // namespace
}  // namespace oddsweep::studies
