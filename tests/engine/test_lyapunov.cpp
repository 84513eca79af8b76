// The largest Lyapunov exponent, return map and drift rate (engine/orbit/lyapunov.hpp) against
// known answers: the Lorenz attractor's 0.9056 1/s (Viswanath 1998), the same whatever the
// renormalisation interval; the leading eigenvalue of an attracting equilibrium (Lorenz below
// rho = 1); the Hopf normal form's stable cycle (tests/engine/orbit_test_models.hpp): 0 for the
// textbook exponent, exactly -2 mu (its Floquet exponent, ln of the multiplier
// exp(-4 pi mu / w) over the period 2 pi / w) once the time shift is projected out, its return
// map a fixed point returning every 2 pi / w; with the drift u' = |z|^2 the drift's zero
// exponent, which the time shift alone leaves, projected out too, and the drift rate mu
// exactly. The `lyapunov:` block: its mistakes refused with their place, its jobs the same
// whatever the threads.
#include "job_lyapunov.hpp"
#include "lyapunov.hpp"
#include "error.hpp"
#include "orbit_test_models.hpp"
#include "plan.hpp"
#include "study.hpp"
#include "study_test_models.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace oddsweep {
namespace {

using test_models::Lorenz;
using test_models::PolarNormalForm;
constexpr double kPi = std::numbers::pi;

LyapunovSettings settings(double transient, double duration, double renormalise, int batches) {
  LyapunovSettings s;
  s.flow.rtol = 1e-9;
  s.flow.atol = 1e-12;
  s.transient = transient;
  s.duration = duration;
  s.renormalise = renormalise;
  s.batches = batches;
  return s;
}

// Viswanath's 0.9056 within 0.02 and within 3 standard errors, at tau = 1 s and 0.1 s, the two
// within 3 of their combined errors of each other: the renormalisation does not change it.
TEST(Lyapunov, LorenzLargestExponentWhateverTheRenormalisation) {
  const Lorenz lorenz(10, 28, 8.0 / 3.0);
  const Lyapunov coarse = largest_lyapunov(lorenz, settings(20, 1000, 1.0, 20), {}, nullptr);
  const Lyapunov fine = largest_lyapunov(lorenz, settings(20, 500, 0.1, 20), {}, nullptr);
  for (const Lyapunov* l : {&coarse, &fine}) {
    ASSERT_TRUE(l->ok) << l->reason;
    EXPECT_NEAR(l->exponent.mean, 0.9056, 0.02);
    EXPECT_NEAR(l->exponent.mean, 0.9056, 3 * l->exponent.standard_error);
    EXPECT_GT(l->exponent.standard_error, 0);
    EXPECT_LT(l->exponent.lower, l->exponent.mean);
    EXPECT_GT(l->exponent.upper, l->exponent.mean);
  }
  EXPECT_EQ(coarse.intervals, 1000);
  EXPECT_EQ(fine.intervals, 5000);
  const double combined = std::hypot(coarse.exponent.standard_error, fine.exponent.standard_error);
  EXPECT_NEAR(coarse.exponent.mean, fine.exponent.mean, 3 * combined);
  // The attractor keeps returning to the hyperplane through its state after the transient.
  EXPECT_GT(coarse.crossing_times.size(), 500u);
}

TEST(Lyapunov, AttractingEquilibriumGivesItsLeadingEigenvalue) {
  const double sigma = 10, rho = 0.5;
  const Lorenz lorenz(sigma, rho, 8.0 / 3.0);
  const double leading =
      (-(sigma + 1) + std::sqrt((sigma - 1) * (sigma - 1) + 4 * sigma * rho)) / 2;
  const Lyapunov l = largest_lyapunov(lorenz, settings(10, 100, 1, 10), {}, nullptr);
  ASSERT_TRUE(l.ok) << l.reason;
  EXPECT_NEAR(l.exponent.mean, leading, 1e-5);
  EXPECT_LT(l.exponent.standard_error, 1e-5);
  EXPECT_TRUE(l.crossing_times.empty());  // at rest there is no flow to cut
}

TEST(Lyapunov, StableCycleZeroThenItsFloquetExponentAndAFixedPointReturnMap) {
  const double mu = 0.25, w = 2;
  const PolarNormalForm hopf(mu, w, -1, 0, 0.3, false);
  LyapunovSettings s = settings(40, 100, 1, 10);
  const Lyapunov plain = largest_lyapunov(hopf, s, {}, nullptr);
  ASSERT_TRUE(plain.ok) << plain.reason;
  EXPECT_NEAR(plain.exponent.mean, 0, 1e-5);
  EXPECT_NEAR(plain.exponent.mean, 0, 3 * plain.exponent.standard_error + 1e-9);
  s.project_time = true;
  const Lyapunov floquet = largest_lyapunov(hopf, s, {}, nullptr);
  ASSERT_TRUE(floquet.ok) << floquet.reason;
  EXPECT_NEAR(floquet.exponent.mean, -2 * mu, 1e-6);
  // The return map: one point, every period, on the circle of radius sqrt(mu).
  ASSERT_GE(plain.crossing_times.size(), 30u);
  for (std::size_t c = 1; c < plain.crossing_times.size(); ++c) {
    EXPECT_NEAR(plain.crossing_times[c] - plain.crossing_times[c - 1], 2 * kPi / w, 1e-7);
    EXPECT_NEAR(
        (plain.crossing_states.row(static_cast<Eigen::Index>(c)) - plain.crossing_states.row(0))
            .norm(),
        0, 1e-7);
  }
  EXPECT_NEAR(plain.crossing_states.row(0).norm(), std::sqrt(mu), 1e-7);
}

TEST(Lyapunov, SymmetryProjectedAndItsDriftRate) {
  const double mu = 0.25, w = 2;
  const PolarNormalForm drifting(mu, w, -1, 0, 0.3, true);
  const OrbitSymmetry drift{"drift",
                            [&](double shift, std::span<const double> x, std::span<double> out) {
                              drifting.apply_symmetry(0, shift, x, out);
                            }};
  LyapunovSettings s = settings(40, 100, 1, 10);
  s.project_time = true;
  const Lyapunov time_only = largest_lyapunov(drifting, s, {}, &drift);
  const Lyapunov both = largest_lyapunov(drifting, s, {&drift, 1}, &drift);
  ASSERT_TRUE(time_only.ok && both.ok) << time_only.reason << both.reason;
  EXPECT_NEAR(time_only.exponent.mean, 0, 1e-5);  // the drift's direction is left
  EXPECT_NEAR(both.exponent.mean, -2 * mu, 1e-6);
  // u' = |z|^2 = mu on the cycle: the rate, each batch's, exactly (to the transient's e^-20).
  EXPECT_NEAR(both.rate.mean, mu, 1e-7);
  EXPECT_LT(both.rate.upper - both.rate.lower, 1e-7);
  ASSERT_EQ(both.rate.batches.size(), 10u);
  EXPECT_EQ(both.crossing_drift.size(), both.crossing_times.size());
  EXPECT_NEAR(both.crossing_drift[1] - both.crossing_drift[0], mu * 2 * kPi / w, 1e-6);
}

TEST(Lyapunov, BatchMeanIntervalIsStudents) {
  const BatchMean m = batch_mean({1, 2, 3, 4}, 0.95);
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  EXPECT_NEAR(m.standard_error, std::sqrt(5.0 / 3.0 / 4.0), 1e-15);
  EXPECT_NEAR(m.upper - m.mean, 3.182446305284263 * m.standard_error, 1e-12);  // t_{0.975, 3}
}

ModelRegistry registry() {
  ModelRegistry models;
  models.add(test_models::toy_info());
  models.add(test_models::lorenz_info());
  return models;
}

/// The StudyError of parsing `block` as the lyapunov block of a Lorenz study.
std::string block_error(const std::string& block) {
  try {
    parse_study_text("study: t\nmodel: lorenz\n" + block, "s.yaml", registry());
  } catch (const StudyError& e) {
    return e.what();
  }
  return "";
}

TEST(LyapunovBlock, MistakesAreRefusedWithTheirPlace) {
  EXPECT_EQ(block_error("lyapunov:\n  duration: 10\n  renormalise: 1\n"),
            "s.yaml:4:3: lyapunov.transient: required key is missing (s from the model's initial "
            "state to the start of the average)");
  EXPECT_EQ(block_error("lyapunov:\n  transient: 1\n  duration: 10\n  renormalise: 0.3\n"),
            "s.yaml:5:13: lyapunov.duration: needs a whole number of batches (10), each a whole "
            "number of renormalise intervals (0.3 s)");
  EXPECT_EQ(block_error("lyapunov:\n  transient: 1\n  duration: 10\n  renormalise: 1\n"
                        "  batches: 1\n")
                .rfind("s.yaml:7:12: lyapunov.batches: must be from 2", 0),
            0u);
  const std::string project = block_error(
      "lyapunov:\n  transient: 1\n  duration: 10\n  renormalise: 1\n  project: [time, spin]\n");
  EXPECT_EQ(project,
            "s.yaml:7:19: lyapunov.project[1]: 'spin' is neither time (the flow's "
            "direction) nor a symmetry of model 'lorenz' (allowed: time)");
  const std::string column = block_error(
      "lyapunov:\n  transient: 1\n  duration: 10\n  renormalise: 1\n  section: {series: state}\n");
  EXPECT_EQ(column,
            "s.yaml:7:21: lyapunov.section.series: series 'state' has 3 columns: name one "
            "(column)");
  const std::string unknown = block_error(
      "lyapunov:\n  transient: 1\n  duration: 10\n  renormalise: 1\n"
      "  section: {series: state, column: w}\n");
  EXPECT_EQ(unknown,
            "s.yaml:7:36: lyapunov.section.column: series 'state' has no column 'w': "
            "did you mean 'x', 'y' or 'z'? (columns: x, y, z)");
  EXPECT_NE(block_error("lyapunov:\n  transient: 1\n  duration: 10\n  renormalise: 1\n"
                        "  section: {series: state, column: z, direction: 0}\n")
                .find("needs +1 (rising) or -1 (falling)"),
            std::string::npos);
  EXPECT_NE(block_error("lyapunov:\n  transient: 1\n  duration: 10\n  renormalise: 1\n"
                        "  rate: spin\n")
                .find("lyapunov.rate: 'spin' is not one of the symmetries of model 'lorenz'"),
            std::string::npos);
  EXPECT_EQ(block_error("lyapunov:\n  transient: 1\n  duration: 10\n  renormalise: 1\n"
                        "  section: {series: state, column: z, level: 27, direction: -1}\n"),
            "");
}

// The block over a sweep of rho: the equilibrium's and the attractor's jobs, each the same
// (values compared) on 1 and 2 threads, the section a level of the series' column z.
TEST(LyapunovBlock, JobsOverTheSweepWhateverTheThreads) {
  const ModelRegistry models = registry();
  const Study study = parse_study_text(
      "study: t\nmodel: lorenz\nsweep:\n  rho: [0.5, 28]\n"
      "lyapunov:\n  transient: 10\n  duration: 40\n  renormalise: 0.5\n  batches: 4\n"
      "  section: {series: state, column: z, level: 27, direction: -1}\n",
      "s.yaml", models);
  ASSERT_TRUE(study.lyapunov.has_value());
  EXPECT_EQ(study.lyapunov->section.column, 2u);
  EXPECT_EQ(study.lyapunov->rtol, 1e-9);  // the study's integrator's by default
  const ModelInfo& info = models.find("lorenz");
  const Plan plan(study, info);
  const LyapunovTable one = job_lyapunovs(study, info, plan, 1);
  const LyapunovTable two = job_lyapunovs(study, info, plan, 2);
  ASSERT_EQ(one.jobs.size(), 2u);
  for (std::size_t j = 0; j < 2; ++j) {
    ASSERT_TRUE(one.jobs[j].result.ok) << one.jobs[j].result.reason;
    EXPECT_EQ(one.jobs[j].result.exponent.batches, two.jobs[j].result.exponent.batches);
    EXPECT_EQ(one.jobs[j].result.crossing_times, two.jobs[j].result.crossing_times);
  }
  EXPECT_LT(one.jobs[0].result.exponent.mean, 0);
  EXPECT_GT(one.jobs[1].result.exponent.mean, 0.5);
  const Lyapunov& chaos = one.jobs[1].result;
  ASSERT_GT(chaos.crossing_times.size(), 10u);
  for (Eigen::Index c = 0; c < chaos.crossing_states.rows(); ++c) {
    EXPECT_NEAR(chaos.crossing_states(c, 2), 27, 1e-6);  // on the section
  }
  EXPECT_EQ(one.state_size, 3u);
  EXPECT_NE(lyapunov_summary(one).find("lyapunov: 2 of 2 jobs"), std::string::npos);
}

}  // namespace
}  // namespace oddsweep
