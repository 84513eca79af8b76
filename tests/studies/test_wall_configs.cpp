// The known answers of the odd-wall studies in configs/ (each file's header lists them), job by
// job as `oddsweep run` resolves and runs them: odd_ratio.yaml (the S2 calibration and its
// cubic), steering_nu_o.yaml (Fig. 4: alpha, ell, spin against kappa_a), rayleigh_growth.yaml
// and point_force_field.yaml (the continuum theory curves of Fig. 4e, 4f) and
// wall_geometry.yaml (the tables for drawing the wall).
#include "integrate.hpp"
#include "model_run.hpp"
#include "plan.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace {

using Observables = std::map<std::string, double>;

/// A study of configs/ with its plan, resolver and integrator, running single jobs.
class ConfigStudy {
 public:
  explicit ConfigStudy(const std::string& name)
      : registry_(oddsweep::studies::test_support::all_models()),
        study_(
            oddsweep::parse_study(oddsweep::studies::test_support::config_path(name), registry_)),
        info_(registry_.find(study_.model)),
        plan_(study_, info_),
        resolver_(study_, info_),
        integrator_(study_.integrator) {}

  const oddsweep::Study& study() const { return study_; }
  const oddsweep::Plan& plan() const { return plan_; }
  double axis(std::uint64_t job, std::size_t a = 0) const { return plan_.axis_values(job)[a]; }

  Observables run(std::uint64_t job) {
    const auto model = info_.create(
        oddsweep::ParameterValues(info_.parameters, resolver_.resolve(plan_.axis_values(job))));
    const oddsweep::RunResult result = integrator_.run(*model, info_, false);
    EXPECT_EQ(result.status, oddsweep::JobStatus::ok) << result.message;
    Observables named;
    for (std::size_t k = 0; k < info_.observables.size(); ++k) {
      named[info_.observables[k].name] = result.observables[k];
    }
    return named;
  }

 private:
  oddsweep::ModelRegistry registry_;
  oddsweep::Study study_;
  const oddsweep::ModelInfo& info_;
  oddsweep::Plan plan_;
  oddsweep::ParameterResolver resolver_;
  oddsweep::Integrator integrator_;
};

}  // namespace

TEST(OddRatioStudy, CalibratesTheCubicOfItsHeader) {
  ConfigStudy s("odd_ratio.yaml");
  ASSERT_EQ(s.plan().job_count(), 41u);
  EXPECT_EQ(s.axis(20), 0.0);  // the passive wall
  // Every fifth job: r = kappa_a / kappa = -1, -0.75, ..., 1.
  std::vector<double> r, nu_o;
  Observables passive;
  for (std::uint64_t job = 0; job <= 40; job += 5) {
    const Observables o = s.run(job);
    r.push_back(s.axis(job));
    nu_o.push_back(o.at("nu_o"));
    EXPECT_LE(o.at("max_force_residual"), 1e-10) << "job " << job;
    EXPECT_LT(o.at("relaxation_eigenvalue"), 0.0) << "job " << job;
    if (job == 20) passive = o;
  }
  for (std::size_t k = 0; k < r.size(); ++k) {
    EXPECT_NEAR(nu_o[k], -nu_o[r.size() - 1 - k], 1e-6 * std::abs(nu_o[k]) + 1e-12);
  }
  EXPECT_LT(std::abs(passive.at("nu_o")), 1e-12);
  // Regression pins of the header's answers (the symmetry and force balance above are exact).
  EXPECT_NEAR(passive.at("nu"), 0.998, 5e-4);
  EXPECT_NEAR(passive.at("E"), 108.0, 0.5);
  Eigen::MatrixXd V(static_cast<Eigen::Index>(r.size()), 2);
  Eigen::VectorXd b(static_cast<Eigen::Index>(r.size()));
  for (std::size_t k = 0; k < r.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    V(i, 0) = r[k];
    V(i, 1) = std::pow(r[k], 3);
    b[i] = nu_o[k];
  }
  const Eigen::Vector2d c = V.colPivHouseholderQr().solve(b);
  // Regression pins; the paper's 0.58 r - 0.03 r^3 and the gap: tests/studies/test_odd_ratio.cpp.
  EXPECT_NEAR(c[0], 0.621, 2e-3);
  EXPECT_NEAR(c[1], -0.016, 2e-3);
  std::printf(
      "[ measured ] configs/odd_ratio.yaml, every fifth job: nu^o = %.4f r %+.4f r^3, "
      "rms %.1e\n",
      c[0], c[1], std::sqrt((V * c - b).squaredNorm() / static_cast<double>(r.size())));
}

TEST(SteeringStudy, TheExtremeJobsAreMirrorImagesWithTheHeadersAnswers) {
  ConfigStudy s("steering_nu_o.yaml");
  ASSERT_EQ(s.plan().job_count(), 21u);
  EXPECT_EQ(s.axis(10), 0.0);
  EXPECT_EQ(s.axis(20), 22e-3);
  ASSERT_TRUE(s.study().record.has_value());
  EXPECT_EQ(s.study().record->jobs, (std::vector<std::uint64_t>{0, 10, 20}));
  const Observables plus = s.run(20), minus = s.run(0);
  for (const char* odd : {"alpha", "ell", "spin", "shear_loop_area"}) {
    EXPECT_NEAR(minus.at(odd), -plus.at(odd), 1e-6 * std::abs(plus.at(odd))) << odd;
  }
  // Regression pins of the header's answers; their signs are the continuum's
  // (docs/physics/continuum.md#steering), the mirror pairs above exact symmetry.
  EXPECT_NEAR(plus.at("nu_o"), 0.283, 1e-3);
  EXPECT_NEAR(plus.at("alpha"), -0.0406, 5e-4);
  EXPECT_NEAR(plus.at("ell"), -0.0567, 5e-4);
  EXPECT_NEAR(plus.at("spin"), 0.173, 1e-3);
  EXPECT_NEAR(plus.at("restitution"), 0.62, 0.01);
  EXPECT_NEAR(plus.at("contact_time"), 1.24, 0.005);
  EXPECT_LT(plus.at("max_bond_strain"), 3.5e-3);
}

TEST(TheoryStudies, RayleighGrowthAndPointForceHaveTheHeadersSigns) {
  ConfigStudy rayleigh("rayleigh_growth.yaml");
  ASSERT_EQ(rayleigh.plan().job_count(), 201u);
  EXPECT_EQ(rayleigh.axis(100), 0.0);
  EXPECT_LT(std::abs(rayleigh.run(100).at("q_x")), 1e-12);
  for (std::uint64_t job : {110u, 150u, 200u}) {
    const double q = rayleigh.run(job).at("q_x");
    EXPECT_LT(q, 0.0) << "nu^o = " << rayleigh.axis(job);
    EXPECT_NEAR(rayleigh.run(200 - job).at("q_x"), -q, 1e-12);
  }
  ConfigStudy field("point_force_field.yaml");
  ASSERT_EQ(field.plan().job_count(), 50u * 91u);
  for (std::uint64_t job : {0u, 45u, 2000u, 4549u}) {
    const Observables o = field.run(job);
    EXPECT_NEAR(o.at("contact_tilt"), 0.2 / field.axis(job, 0), 1e-12);  // nu^o F / (E r)
    EXPECT_LT(o.at("alpha_specular"), 0.0);
  }
}

TEST(WallGeometryStudy, EveryTableFitsInTheRowRange) {
  ConfigStudy s("wall_geometry.yaml");
  const std::size_t rows = 320;
  ASSERT_EQ(s.plan().job_count(), 5 * rows);
  const double counts[] = {126, 173, 314, 108, 48};
  for (std::uint64_t table = 0; table < 5; ++table) {
    const Observables last = s.run(table * rows + rows - 1);
    EXPECT_EQ(last.at("count"), counts[table]);
    EXPECT_LE(last.at("count"), static_cast<double>(rows));
  }
  EXPECT_EQ(s.run(0).at("fixed_y"), 1.0);  // vertex 0: anchored
}
