// The passive projectile against the odd wall (studies/wall_impact.hpp; paper Fig. 4): the
// mirror symmetry kappa_a -> -kappa_a of alpha, spin, ell and the S1-S2 loop, their zero at
// kappa_a = 0, the disc turned only by friction, the continuum predictions of the signs (the
// point-force slope for alpha, the Rayleigh-wave growth for ell) against the lattice, the
// odd ratio reported with the calibration's, the series widths of the registered table, and
// the vertex discs (their Jacobian and pattern, the mirror (kappa_a, disc_arm) ->
// (-kappa_a, -disc_arm), what they change).
#include "wall_impact.hpp"

#include "continuum.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "model_run.hpp"
#include "odd_ratio.hpp"
#include "registry.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace os = oddsweep::studies;
namespace continuum = oddsweep::studies::continuum;

namespace {

constexpr double kExperimentalKappaA = 22e-3;  // N m/rad, the top of the experiments' range

using Observables = std::map<std::string, double>;

/// Runs one impact with the registered table and integrator settings (rtol 1e-9).
Observables run(const os::WallImpactSetup& setup, long* steps = nullptr) {
  const oddsweep::ModelInfo info = os::wall_impact_info();
  oddsweep::Integrator integrator(info.integrator);
  const os::WallImpact model(setup);
  const oddsweep::RunResult result = integrator.run(model, info, false);
  EXPECT_EQ(result.status, oddsweep::JobStatus::ok) << result.message;
  if (steps) *steps = result.stats.steps;
  Observables named;
  for (std::size_t k = 0; k < info.observables.size(); ++k) {
    named[info.observables[k].name] = result.observables[k];
  }
  return named;
}

os::WallImpactSetup at(double kappa_a) {
  os::WallImpactSetup s;
  s.material.kappa_a = kappa_a;
  return s;
}

/// The three runs every test below compares: +kappa_a, -kappa_a and 0, computed once.
struct Runs {
  Observables plus, minus, zero;
  double seconds_per_run = 0;
  long steps = 0;
};
const Runs& runs() {
  static const Runs r = [] {
    Runs out;
    const auto start = std::chrono::steady_clock::now();
    out.plus = run(at(kExperimentalKappaA), &out.steps);
    out.seconds_per_run =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.minus = run(at(-kExperimentalKappaA));
    out.zero = run(at(0.0));
    return out;
  }();
  return r;
}

}  // namespace

TEST(WallImpact, KappaAToMinusKappaAIsTheMirrorImage) {
  const Runs& r = runs();
  for (const char* odd : {"alpha", "spin", "ell", "shear_loop_area", "px_out_over_py_in", "nu_o"}) {
    EXPECT_NEAR(r.minus.at(odd), -r.plus.at(odd), 1e-6 * std::abs(r.plus.at(odd))) << odd;
    EXPECT_GT(std::abs(r.plus.at(odd)), 0.0) << odd;
  }
  for (const char* even : {"restitution", "max_indentation", "max_bond_strain"}) {
    EXPECT_NEAR(r.minus.at(even), r.plus.at(even), 1e-6 * r.plus.at(even)) << even;
  }
  std::printf(
      "[ measured ] kappa_a = +-22e-3: alpha = %+.6f / %+.6f rad, ell = %+.6f / %+.6f m, "
      "spin = %+.5f rad/s, loop area = %+.3e, nu^o = %+.4f; %.2f s and %ld steps per "
      "impact (rtol 1e-9)\n",
      r.plus.at("alpha"), r.minus.at("alpha"), r.plus.at("ell"), r.minus.at("ell"),
      r.plus.at("spin"), r.plus.at("shear_loop_area"), r.plus.at("nu_o"), r.seconds_per_run,
      r.steps);
}

TEST(WallImpact, NoSteeringWithoutOddStiffness) {
  const Observables& z = runs().zero;
  for (const char* odd : {"alpha", "ell", "spin", "shear_loop_area", "nu_o"}) {
    EXPECT_LT(std::abs(z.at(odd)), 1e-9) << odd;
  }
  EXPECT_EQ(z.at("max_saturated_fraction"), 0.0);
}

TEST(WallImpact, TheDiscBouncesOffTheWall) {
  const Observables& p = runs().plus;
  EXPECT_FALSE(std::isnan(p.at("alpha")));  // released, moving up
  EXPECT_GT(p.at("restitution"), 0.1);
  EXPECT_LT(p.at("restitution"), 1.0);  // hinge damping and contacts dissipate
  EXPECT_GT(p.at("contact_time"), 0.0);
  EXPECT_LT(p.at("deepest_time"), p.at("contact_time") + 0.01);
  EXPECT_GT(p.at("max_indentation"), 0.0);
  EXPECT_LT(p.at("max_bond_strain"), 5e-3);  // the bars stay near-rigid
  EXPECT_GT(p.at("max_saturated_fraction"), 0.0);
  std::printf(
      "[ measured ] restitution %.4f, contact %.3f s, indentation %.4f m at %.3f s, "
      "bond strain %.2e, saturated motors %.1f %%\n",
      p.at("restitution"), p.at("contact_time"), p.at("max_indentation"), p.at("deepest_time"),
      p.at("max_bond_strain"), 100 * p.at("max_saturated_fraction"));
}

TEST(WallImpact, ContinuumSignsAgreeWithTheLattice) {
  const Observables& p = runs().plus;
  const double nu_o = p.at("nu_o");
  ASSERT_GT(nu_o, 0.0);
  // Point force (Eq. (5)): the surface under the contact tilts by nu^o F / (E w), which turns a
  // specular bounce by -2 atan(tilt): sgn(alpha) = -sgn(nu^o).
  const continuum::PointForce load{1.0, 1.0, nu_o, 1e-3};  // sizes illustrative: signs only
  const double alpha_specular = -2.0 * std::atan(continuum::contact_tilt(load, 0.1));
  EXPECT_EQ(std::signbit(p.at("alpha")), std::signbit(alpha_specular));
  EXPECT_LT(p.at("alpha"), 0.0);
  // Rayleigh waves grow as exp(q_x x): the vibrations lean to the side they grow towards.
  const double q_x = continuum::rayleigh_growth(nu_o);
  EXPECT_EQ(std::signbit(p.at("ell")), std::signbit(q_x));
  EXPECT_LT(p.at("ell"), 0.0);  // the paper's Fig. 4c: kappa_a > 0 vibrates the left edge
  std::printf(
      "[ measured ] nu^o = %.4f: alpha %+.4f rad (specular bounce: sign %+.0f), "
      "ell %+.4f m, q~_x %+.4f\n",
      nu_o, p.at("alpha"), std::copysign(1.0, alpha_specular), p.at("ell"), q_x);
}

TEST(WallImpact, ReportsTheCalibratedOddRatio) {
  // The impact's nu^o is the calibration's exact tangent at this kappa_a; the cubic fit of the
  // odd_ratio study over kappa_a/kappa in [-1, 1] (configs/odd_ratio.yaml: 0.6210 r - 0.0160 r^3)
  // must give it to the fit's residual (rms 1.7e-4). The cubic is a regression pin.
  const double r = kExperimentalKappaA / 48e-3;
  EXPECT_NEAR(runs().plus.at("nu_o"), 0.6210 * r - 0.0160 * r * r * r, 5e-4);
  // Odd in kappa_a to the quasistatic solves' force balance (measured 1.3e-12).
  EXPECT_NEAR(runs().minus.at("nu_o"), -runs().plus.at("nu_o"), 1e-10);
}

TEST(WallImpact, WithoutFrictionTheDiscIsNotTurned) {
  // Frictionless contact forces on a disc point at its centre: no torque, whatever kappa_a.
  os::WallImpactSetup s = at(kExperimentalKappaA);
  s.contact.friction = 0.0;
  s.window = 0.2;
  const Observables o = run(s);
  EXPECT_LT(std::abs(o.at("spin")), 1e-15);  // rounding of r x F with F along r
}

TEST(WallImpact, SeriesWidthsAreThoseOfThePaperWall) {
  const oddsweep::ModelInfo info = os::wall_impact_info();
  ASSERT_EQ(info.series.size(), 4u);
  EXPECT_EQ(info.series[0].width, 48u);  // hexagon_u_y
  EXPECT_EQ(info.series[1].width, 19u);  // column_u_y
  EXPECT_EQ(info.series[2].width, 2u);   // shear
  EXPECT_EQ(info.series[3].width, 6u);   // projectile
  os::WallImpactSetup small;
  small.shape = {3, 6, true};
  const os::WallImpact model(small);
  std::vector<double> y(model.state_size()), values(75);
  model.initial_state(y);
  try {
    model.series(0.0, y, values);
    FAIL() << "a 3 x 6 wall recorded series of the 5 x 10 widths";
  } catch (const oddsweep::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("5 x 10"), std::string::npos) << e.what();
  }
  // At t = 0 the disc sits start_gap above the wall, moving down at 0.5 m/s on the axis.
  const os::WallImpact paper(os::WallImpactSetup{});
  std::vector<double> y0(paper.state_size()), series(75);
  paper.initial_state(y0);
  paper.series(0.0, y0, series);
  // Layout: 48 hexagons, 19 columns, (S1, S2), then (X, Y, phi, V_x, V_y, Omega).
  EXPECT_NEAR(series[69], paper.axis(), 1e-15);
  EXPECT_EQ(series[70], paper.start_height());
  EXPECT_EQ(series[72], 0.0);
  EXPECT_EQ(series[73], -0.5);
  for (int k = 0; k < 69; ++k) EXPECT_EQ(series[k], 0.0);  // the wall at rest
}

TEST(WallImpact, RegisteredFactoryMapsEveryParameter) {
  const oddsweep::ModelInfo info = os::wall_impact_info();
  const auto model =
      info.create(os::test_support::with_overrides(info, {{"kappa_a", 0.01},
                                                          {"projectile_radius", 0.12},
                                                          {"offset", 0.02},
                                                          {"friction", 0.3},
                                                          {"window", 1.5},
                                                          {"rows", 4}}));
  const auto& impact = dynamic_cast<const os::WallImpact&>(*model);
  const os::WallImpactSetup& s = impact.setup();
  EXPECT_EQ(s.material.kappa_a, 0.01);
  EXPECT_EQ(s.projectile.radius, 0.12);
  EXPECT_EQ(s.projectile.mass, 8.2);
  EXPECT_EQ(s.projectile.speed, 0.5);
  EXPECT_EQ(s.contact.friction, 0.3);
  EXPECT_EQ(s.window, 1.5);
  EXPECT_EQ(s.shape.rows, 4);
  EXPECT_EQ(impact.lattice().environment().bodies[0].x, impact.axis() + 0.02);
  EXPECT_EQ(impact.lattice().environment().bodies[0].inertia, 0.5 * 8.2 * 0.12 * 0.12);
  // The disc's lowest gap to a vertex is start_gap (1 mm) at t = 0.
  double gap = 1e9;
  const auto& lattice = impact.lattice();
  const auto& disc = lattice.environment().bodies[0];
  for (const auto& v : lattice.geometry().vertices) {
    gap = std::min(gap, std::hypot(v.x - disc.x, v.y - disc.y) - disc.radius - v.radius);
  }
  EXPECT_NEAR(gap, 1e-3, 1e-12);
}

// ---- vertex discs ------------------------------------------------------------------------------

namespace {

constexpr double kDiscInertia = 6.25e-5;  // kg m^2, m r_v^2 / 2 (the hardware's)

os::WallImpactSetup with_discs(double kappa_a, double arm) {
  os::WallImpactSetup s = at(kappa_a);
  s.discs.inertia = kDiscInertia;
  s.discs.arm = arm;
  return s;
}

}  // namespace

TEST(WallImpactDiscs, AnalyticJacobianMatchesCentralDifferencesInContact) {
  // A small wall with discs, the projectile pressed into it and everything moving (the discs
  // spinning, the projectile turning): the dense Jacobian against central differences of the
  // rhs, and the sparse one equal to it inside a pattern that holds every non-zero entry.
  os::WallImpactSetup s = with_discs(10e-3, 1.0);
  s.shape = {2, 3, true};
  const os::WallImpact model(s);
  const std::size_t size = model.state_size(), n = model.lattice().state_size();
  const std::size_t P = model.lattice().coordinates();
  const auto B = static_cast<std::size_t>(model.lattice().body_coordinate(0));
  std::vector<double> y(size);
  model.initial_state(y);
  y[B + 1] -= s.projectile.start_gap + 4e-4;  // 0.4 mm into the nearest vertex
  std::mt19937 random(3);
  std::uniform_real_distribution<double> noise(-1.0, 1.0);
  for (std::size_t i = P; i < size; ++i) {
    if (i < n) y[i] += 0.05 * noise(random);
    if (i >= n + model.discs().count()) y[i] = 3.0 * noise(random);
  }
  y[P + B + 2] = 1.5;
  const auto rhs = [&](const std::vector<double>& state) {
    std::vector<double> dydt(size);
    model.rhs(0.0, state, dydt);
    return dydt;
  };
  Eigen::MatrixXd jac(static_cast<Eigen::Index>(size), static_cast<Eigen::Index>(size));
  model.dense_jacobian(0.0, y, jac);
  const oddsweep::SparsityPattern pattern = *model.sparsity();
  std::vector<double> values(pattern.nonzeros());
  model.sparse_jacobian(0.0, y, values);
  Eigen::MatrixXd sparse = Eigen::MatrixXd::Zero(jac.rows(), jac.cols());
  for (std::size_t c = 0; c < size; ++c) {
    for (auto k = pattern.col_start[c]; k < pattern.col_start[c + 1]; ++k) {
      sparse(pattern.row_index[k], static_cast<Eigen::Index>(c)) = values[k];
    }
  }
  EXPECT_LE((sparse - jac).cwiseAbs().maxCoeff(), 1e-9 * jac.cwiseAbs().maxCoeff());
  double largest_error = 0.0;
  for (std::size_t c = 0; c < size; ++c) {
    const double h = c < P ? 1e-8 : 1e-6;
    std::vector<double> up = y, down = y;
    up[c] += h;
    down[c] -= h;
    const std::vector<double> fu = rhs(up), fd = rhs(down);
    for (std::size_t r = 0; r < size; ++r) {
      const double entry = jac(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
      const double error = std::abs(entry - (fu[r] - fd[r]) / (2 * h));
      largest_error = std::max(largest_error, error / std::max(1.0, std::abs(entry)));
      // (a disc's spin row is ~1e4 rad/s^2, I_d = 6.25e-5: over h = 1e-8 m its rounding
      // alone is ~1e-4)
      EXPECT_LT(error, 1e-4 * std::max(1.0, std::abs(entry))) << r << " " << c;
    }
  }
  std::printf("[ measured ] largest relative error of the Jacobian with discs: %.2e\n",
              largest_error);
}

namespace {

/// At kappa_a = +22e-3: point vertices, discs on each arm and on a bearing; and discs at
/// -22e-3 on the -1 arm (the mirror image of +22e-3 on +1).
struct DiscRuns {
  Observables point, arm_plus, arm_minus, bearing, mirrored;
  double point_seconds = 0, disc_seconds = 0;
  long point_steps = 0, disc_steps = 0;
};
const DiscRuns& disc_runs() {
  static const DiscRuns r = [] {
    DiscRuns out;
    const auto seconds_since = [](auto start) {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    auto start = std::chrono::steady_clock::now();
    out.point = run(at(kExperimentalKappaA), &out.point_steps);
    out.point_seconds = seconds_since(start);
    start = std::chrono::steady_clock::now();
    out.arm_plus = run(with_discs(kExperimentalKappaA, 1.0), &out.disc_steps);
    out.disc_seconds = seconds_since(start);
    out.arm_minus = run(with_discs(kExperimentalKappaA, -1.0));
    out.bearing = run(with_discs(kExperimentalKappaA, 0.0));
    out.mirrored = run(with_discs(-kExperimentalKappaA, -1.0));
    return out;
  }();
  return r;
}

}  // namespace

TEST(WallImpactDiscs, MirrorWithTheArmAndWhatTheDiscsChangeIsTheDocumentedTable) {
  // The mirror image of the motion at (kappa_a, disc_arm) is the motion at (-kappa_a,
  // -disc_arm); docs/physics/odd-wall.md#vertex-discs: the observables at kappa_a = +22e-3
  // with point vertices, discs (I_d = 6.25e-5 kg m^2) on either arm and on a bearing.
  const DiscRuns& r = disc_runs();
  for (const char* odd : {"alpha", "spin", "ell", "shear_loop_area", "px_out_over_py_in"}) {
    EXPECT_NEAR(r.mirrored.at(odd), -r.arm_plus.at(odd), 1e-6 * std::abs(r.arm_plus.at(odd)))
        << odd;
  }
  for (const char* even : {"restitution", "max_indentation", "contact_time"}) {
    EXPECT_NEAR(r.mirrored.at(even), r.arm_plus.at(even), 1e-6 * r.arm_plus.at(even)) << even;
  }
  const struct {
    const char* name;
    double point, plus, minus, bearing;
  } table[] = {
      {"alpha", -0.04068, -0.04961, -0.03177, -0.09913},
      {"spin", 0.1730, -0.07107, 0.3122, 0.01550},
      {"restitution", 0.6229, 0.6188, 0.6243, 0.6373},
      {"ell", -0.05670, -0.06184, -0.05437, -0.05528},
      {"shear_loop_area", 8.352e-4, 8.680e-4, 7.367e-4, 1.0017e-3},
  };
  std::printf("[ measured ] kappa_a = +22e-3 | point | disc_arm +1 | -1 | 0:\n");
  for (const auto& row : table) {
    std::printf("[ measured ]   %-16s %+.6e %+.6e %+.6e %+.6e\n", row.name, r.point.at(row.name),
                r.arm_plus.at(row.name), r.arm_minus.at(row.name), r.bearing.at(row.name));
    EXPECT_NEAR(r.point.at(row.name), row.point, 1e-3 * std::abs(row.point)) << row.name;
    EXPECT_NEAR(r.arm_plus.at(row.name), row.plus, 1e-3 * std::abs(row.plus)) << row.name;
    EXPECT_NEAR(r.arm_minus.at(row.name), row.minus, 1e-3 * std::abs(row.minus)) << row.name;
    EXPECT_NEAR(r.bearing.at(row.name), row.bearing, 1e-3 * std::abs(row.bearing)) << row.name;
  }
  std::printf("[ measured ]   seconds per impact %.3f (point) %.3f (discs); steps %ld / %ld\n",
              r.point_seconds, r.disc_seconds, r.point_steps, r.disc_steps);
}
