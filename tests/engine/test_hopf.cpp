// The first Lyapunov coefficient (engine/search/hopf.cpp) on planar Hopf normal forms with known
// answers (a test-only model; no physics of studies/):
//
//     x' = mu x - w y + f(x, y),   y' = w x + mu y + g(x, y),
//     f = sum f_ij x^i y^j, g = sum g_ij x^i y^j over i + j = 2, 3,
//
// whose cubic coefficient of the polar normal form r' = mu r + a r^3 (r = |(x, y)|) is
// (Guckenheimer & Holmes, Nonlinear Oscillations, eq. (3.4.11))
//
//     a = [f_xxx + f_xyy + g_xxy + g_yyy] / 16
//       + [f_xy (f_xx + f_yy) - g_xy (g_xx + g_yy) - f_xx g_xx + f_yy g_yy] / (16 w).
//
// In the engine's normalisation x = z q + conj(z q) with |q| = 1 (Kuznetsov), q = (1, -i)/sqrt 2
// and |(x, y)| = sqrt 2 |z|, so Re(c1) = 2 a and l1 = Re(c1)/w = 2 a / w. Variants: with a
// quadrature (s' = x^2 + y^2, nothing depends on s) and a free coordinate (u' = v, v' = 0),
// declared as zero modes, which must not change l1; and with the linear rotation saturated
// (|f| capped, as a motor law), which is exactly linear near rest: l1 = 0, a degenerate Hopf
// point. And a shape whose cycle turns the body it lives on (a drift along a rotation): its
// l1 is that of the shape alone, whatever the drift (TurnedShape).
#include "error.hpp"
#include "hopf.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "search.hpp"
#include "study.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace oddsweep {
namespace {

/// Quadratic and cubic coefficients: f20 f11 f02 f30 f21 f12 f03, then the same for g.
using Coefficients = std::array<double, 14>;

/// Guckenheimer & Holmes' a, times 2 / w: l1 in the engine's normalisation.
double known_l1(const Coefficients& c, double w) {
  const double f20 = c[0], f11 = c[1], f02 = c[2], f30 = c[3], f12 = c[5];
  const double g20 = c[7], g11 = c[8], g02 = c[9], g21 = c[11], g03 = c[13];
  const double fxx = 2 * f20, fxy = f11, fyy = 2 * f02, fxxx = 6 * f30, fxyy = 2 * f12;
  const double gxx = 2 * g20, gxy = g11, gyy = 2 * g02, gxxy = 2 * g21, gyyy = 6 * g03;
  const double a = (fxxx + fxyy + gxxy + gyyy) / 16 +
                   (fxy * (fxx + fyy) - gxy * (gxx + gyy) - fxx * gxx + fyy * gyy) / (16 * w);
  return 2 * a / w;
}

class NormalForm final : public Model {
 public:
  NormalForm(double mu, double w, const Coefficients& c, bool zero_modes, double saturation)
      : mu_(mu), w_(w), c_(c), zero_modes_(zero_modes), saturation_(saturation) {}

  std::size_t state_size() const override { return zero_modes_ ? 5 : 2; }
  void initial_state(std::span<double> y) const override {
    std::fill(y.begin(), y.end(), 0.0);
    y[0] = 0.1;
  }
  void rhs(double, std::span<const double> s, std::span<double> dydt) const override {
    const double x = s[0], y = s[1];
    const auto poly = [&](std::size_t o) {
      return c_[o] * x * x + c_[o + 1] * x * y + c_[o + 2] * y * y + c_[o + 3] * x * x * x +
             c_[o + 4] * x * x * y + c_[o + 5] * x * y * y + c_[o + 6] * y * y * y;
    };
    double lx = mu_ * x - w_ * y, ly = w_ * x + mu_ * y;
    if (saturation_ > 0) {  // the linear drive capped at |(lx, ly)| = saturation
      const double size = std::hypot(lx, ly);
      if (size > saturation_) {
        lx *= saturation_ / size;
        ly *= saturation_ / size;
      }
    }
    dydt[0] = lx + poly(0);
    dydt[1] = ly + poly(7);
    if (zero_modes_) {
      dydt[2] = x * x + y * y;  // a quadrature
      dydt[3] = s[4];           // a free coordinate and its rate
      dydt[4] = 0.0;
    }
  }
  std::unique_ptr<Observer> observer() const override { return std::make_unique<None>(); }
  std::optional<Linearisation> linearisation() const override {
    const Eigen::Index n = static_cast<Eigen::Index>(state_size());
    Linearisation lin;
    lin.jacobian = Eigen::MatrixXd::Zero(n, n);
    lin.jacobian.topLeftCorner(2, 2) << mu_, -w_, w_, mu_;
    lin.zero_modes.resize(n, 0);
    if (zero_modes_) {
      lin.jacobian(3, 4) = 1.0;
      lin.zero_modes = Eigen::MatrixXd::Zero(n, 3);
      lin.zero_modes(2, 0) = lin.zero_modes(3, 1) = lin.zero_modes(4, 2) = 1.0;
    }
    lin.rest_state = Eigen::VectorXd::Zero(n);
    return lin;
  }

 private:
  struct None final : Observer {
    bool sample(double, std::span<const double>) override { return false; }
    void finish(std::span<double>) override {}
  };
  double mu_, w_;
  Coefficients c_;
  bool zero_modes_;
  double saturation_;
};

HopfNormalForm form_of(const Model& model) {
  const Linearisation lin = *model.linearisation();
  const LeadingMode mode = leading_mode(lin);
  return hopf_normal_form(model, lin, mode.eigenvalue, mode.eigenvector);
}

// Two generic sets of coefficients, with a < 0 and a > 0 (asserted below).
const Coefficients kSuper = {0.3,  -0.7, 0.5, -1.1, 0.4,  -0.6, 0.2,
                             -0.2, 0.9,  0.1, 0.3,  -0.8, 0.25, -0.9};
const Coefficients kSub = {0.8, 1.3,  -0.4, 0.7,  -0.2, 0.9,  0.6,
                           0.5, -1.2, 0.3,  -0.1, 0.4,  -0.3, 0.5};

TEST(Hopf, PureCubicNormalFormOfBothSigns) {
  // f = sigma x r^2, g = sigma y r^2: a = sigma, l1 = 2 sigma / w.
  for (const double sigma : {-1.5, 0.75}) {
    Coefficients c{};
    c[3] = c[5] = sigma;    // sigma (x^3 + x y^2)
    c[11] = c[13] = sigma;  // sigma (x^2 y + y^3)
    const HopfNormalForm form = form_of(NormalForm(0.0, 2.0, c, false, 0.0));
    EXPECT_NEAR(form.l1, sigma, 1e-6 * std::abs(sigma)) << form.message;
    EXPECT_NEAR(form.eigenvalue.imag(), 2.0, 1e-15);
    EXPECT_EQ(form.criticality, sigma < 0 ? Criticality::supercritical : Criticality::subcritical);
    EXPECT_LT(form.l1_error, 1e-8);
  }
}

TEST(Hopf, QuadraticAndCubicTermsMatchTheTextbookFormula) {
  for (const double w : {1.0, 3.7}) {
    for (const Coefficients* c : {&kSuper, &kSub}) {
      const double expected = known_l1(*c, w);
      const HopfNormalForm form = form_of(NormalForm(0.0, w, *c, false, 0.0));
      EXPECT_NEAR(form.l1, expected, 1e-6 * std::abs(expected)) << w;
      EXPECT_EQ(form.criticality,
                expected < 0 ? Criticality::supercritical : Criticality::subcritical);
    }
  }
  EXPECT_LT(known_l1(kSuper, 1.0), 0);  // the two sets have the two signs at both w
  EXPECT_GT(known_l1(kSub, 1.0), 0);
  EXPECT_LT(known_l1(kSuper, 3.7), 0);
  EXPECT_GT(known_l1(kSub, 3.7), 0);
}

TEST(Hopf, DeclaredZeroModesDoNotChangeL1) {
  // The quadrature is driven by B(q, conj q) = 2 |q|^2 along a zero mode: without the split
  // along E0 the mean correction h11 = A^-1 B(q, conj q) would not exist.
  for (const Coefficients* c : {&kSuper, &kSub}) {
    const double expected = known_l1(*c, 2.5);
    const HopfNormalForm form = form_of(NormalForm(0.0, 2.5, *c, true, 0.0));
    EXPECT_NEAR(form.l1, expected, 1e-6 * std::abs(expected)) << form.message;
  }
}

TEST(Hopf, SaturatedLinearDriveIsDegenerate) {
  // Exactly linear within |A x| < 1 (|x| < 1/w): every difference step below it sees no
  // quadratic or cubic term.
  const HopfNormalForm form = form_of(NormalForm(0.0, 2.0, Coefficients{}, false, 1.0));
  EXPECT_EQ(form.criticality, Criticality::degenerate);
  EXPECT_EQ(form.l1, 0.0);
  EXPECT_FALSE(form.message.empty());
}

TEST(Hopf, NoRestStateNoCoefficient) {
  const NormalForm model(0.0, 2.0, kSuper, false, 0.0);
  Linearisation lin = *model.linearisation();
  lin.rest_state.resize(0);
  const LeadingMode mode = leading_mode(lin);
  const HopfNormalForm form = hopf_normal_form(model, lin, mode.eigenvalue, mode.eigenvector);
  EXPECT_EQ(form.criticality, Criticality::not_computed);
  EXPECT_NE(form.message.find("no rest state"), std::string::npos);
}

// ---- a cycle that drifts along a symmetry -------------------------------------------------------

/// A shape y = (b, c) in R^4 with its own dynamics y' = F(y) (a Hopf pair and a damped pair,
/// mixed by M, with quadratic and cubic terms), seen from a frame that it turns: the state is
/// x = (a, R(phi) b, R(phi) c), phi = arg(a), |a| relaxing to 1, and the body turns at
/// phi' = kappa |y|^2, so
///
///     a' = (1 - |a|) a/|a| + phi' J a,   (b, c)' = R(phi) F(R(phi)^-1 (b, c)) + phi' J (b, c),
///
/// equivariant under rotating a, b and c together (isometries). Its rest states form the
/// circle |a| = 1, y = 0 (one zero mode: J a); the shape's motion does not depend on kappa,
/// so neither does the criticality: the l1 of the turning state equals the l1 of the shape
/// alone, whose rest state has no zero modes, for every kappa. Without the drift's term it
/// would move with kappa (measured: by -0.28 % at kappa = 1.5, +0.74 % at -4, -3.7 % at 20).
class TurnedShape final : public Model {
 public:
  TurnedShape(double kappa, bool turned) : kappa_(kappa), turned_(turned) {
    M_ << 0.0, -2.0, 0.6, 0.3, 1.5, 0.0, -0.4, 0.5, 0.2, 0.7, -1.0, -3.0, -0.5, 0.1, 2.5, -0.8;
    // The first pair is exactly critical: shift the block's growth rate to zero.
    const Eigen::EigenSolver<Eigen::Matrix4d> eigen(M_);
    double growth = -1e300;
    for (int k = 0; k < 4; ++k) growth = std::max(growth, eigen.eigenvalues()(k).real());
    M_ -= growth * Eigen::Matrix4d::Identity();
  }
  std::size_t state_size() const override { return turned_ ? 6 : 4; }
  void initial_state(std::span<double> y) const override { std::fill(y.begin(), y.end(), 0.0); }
  void rhs(double, std::span<const double> s, std::span<double> dydt) const override {
    if (!turned_) {
      const Eigen::Vector4d f = shape(Eigen::Vector4d(s[0], s[1], s[2], s[3]));
      for (int k = 0; k < 4; ++k) dydt[static_cast<std::size_t>(k)] = f[k];
      return;
    }
    const double radius = std::hypot(s[0], s[1]);
    const double cosine = s[0] / radius, sine = s[1] / radius;
    const auto turn = [&](double x, double y, double sign) {  // R(sign phi) (x, y)
      return Eigen::Vector2d(cosine * x - sign * sine * y, sign * sine * x + cosine * y);
    };
    const Eigen::Vector2d b = turn(s[2], s[3], -1), c = turn(s[4], s[5], -1);
    const Eigen::Vector4d f = shape(Eigen::Vector4d(b[0], b[1], c[0], c[1]));
    const double rate = kappa_ * (b.squaredNorm() + c.squaredNorm());
    const Eigen::Vector2d fb = turn(f[0], f[1], 1), fc = turn(f[2], f[3], 1);
    dydt[0] = (1 - radius) * cosine - rate * s[1];
    dydt[1] = (1 - radius) * sine + rate * s[0];
    dydt[2] = fb[0] - rate * s[3];
    dydt[3] = fb[1] + rate * s[2];
    dydt[4] = fc[0] - rate * s[5];
    dydt[5] = fc[1] + rate * s[4];
  }
  std::unique_ptr<Observer> observer() const override { return std::make_unique<None>(); }
  std::optional<Linearisation> linearisation() const override {
    Linearisation lin;
    if (!turned_) {
      lin.jacobian = M_;
      lin.rest_state = Eigen::VectorXd::Zero(4);
      return lin;
    }
    lin.jacobian = Eigen::MatrixXd::Zero(6, 6);
    lin.jacobian(0, 0) = -1.0;  // |a| relaxes; arg(a) is the zero mode
    lin.jacobian.bottomRightCorner(4, 4) = M_;
    lin.zero_modes = Eigen::MatrixXd::Zero(6, 1);
    lin.zero_modes(1, 0) = 1.0;  // J a at a = (1, 0)
    lin.rest_state = Eigen::VectorXd::Zero(6);
    lin.rest_state(0) = 1.0;
    return lin;
  }

 private:
  struct None final : Observer {
    bool sample(double, std::span<const double>) override { return false; }
    void finish(std::span<double>) override {}
  };
  Eigen::Vector4d shape(const Eigen::Vector4d& y) const {
    Eigen::Vector4d f = M_ * y;
    f[0] += 0.4 * y[0] * y[1] - 0.3 * y[2] * y[2] - 0.9 * y[0] * y.squaredNorm();
    f[1] += -0.2 * y[0] * y[0] + 0.5 * y[1] * y[3] + 0.3 * y[1] * y[1] * y[2];
    f[2] += 0.6 * y[0] * y[3] - 0.4 * y[2] * y.squaredNorm();
    f[3] += 0.1 * y[1] * y[1] - 0.7 * y[3] * y[0] * y[0];
    return f;
  }
  Eigen::Matrix4d M_;
  double kappa_;
  bool turned_;
};

TEST(Hopf, DriftAlongASymmetryKeepsTheShapesL1) {
  const HopfNormalForm shape = form_of(TurnedShape(0.0, false));
  ASSERT_NE(shape.criticality, Criticality::not_computed) << shape.message;
  ASSERT_NE(shape.criticality, Criticality::degenerate) << shape.message;
  for (const double kappa : {0.0, 1.5, -4.0, 20.0}) {
    const HopfNormalForm turned = form_of(TurnedShape(kappa, true));
    EXPECT_EQ(turned.criticality, shape.criticality) << turned.message;
    EXPECT_NEAR(turned.l1, shape.l1, 1e-6 * std::abs(shape.l1)) << "kappa = " << kappa;
    std::printf("[ measured ] kappa = %g: l1 %.10g turned, %.10g shape alone\n", kappa, turned.l1,
                shape.l1);
  }
}

// ---- through the threshold search ------------------------------------------------------------

ModelRegistry registry() {
  ModelRegistry models;
  ModelInfo info;
  info.name = "normal_form";
  info.summary = "planar Hopf normal form";
  info.parameters = {{"mu", 0.0, "1/s", -10, 10, "growth rate"},
                     {"w", 2.0, "rad/s", 0, 10, "frequency"},
                     {"sigma", -1.0, "1", -10, 10, "cubic coefficient"}};
  info.create = [](const ParameterValues& p) -> std::unique_ptr<Model> {
    Coefficients c{};
    c[3] = c[5] = c[11] = c[13] = p("sigma");
    return std::make_unique<NormalForm>(p("mu"), p("w"), c, false, 0.0);
  };
  models.add(info);
  return models;
}

TEST(Hopf, ThresholdStoresCriticalityAndTheCycleLaw) {
  // r' = mu r + sigma r^3: the cycle |(x, y)|^2 = -mu/sigma, i.e. x = 2 r Re(q e^{iwt}) with
  // |(x, y)| = sqrt 2 r: r^2 = -mu / (2 sigma), d r^2/d mu = -1/(2 sigma).
  const ModelRegistry models = registry();
  for (const double sigma : {-2.0, 0.5}) {
    const Study study = parse_study_text(
        "study: t\nmodel: normal_form\nparameters: {sigma: " + std::to_string(sigma) +
            "}\nthreshold: {parameter: mu, bracket: [-1, 2], criterion: growth_rate}\n",
        "t.yaml", models);
    const ModelInfo& info = models.find(study.model);
    const ThresholdResult result = locate_threshold(study, info, Plan(study, info), 1);
    const ThresholdPoint& p = result.points.at(0);
    ASSERT_TRUE(p.found && p.hopf) << p.message;
    EXPECT_EQ(p.criticality, sigma < 0 ? Criticality::supercritical : Criticality::subcritical);
    EXPECT_NEAR(p.lyapunov_coefficient, sigma, 1e-6 * std::abs(sigma));
    EXPECT_NEAR(p.radius_squared_slope, -1 / (2 * sigma), 1e-6 / std::abs(sigma));
  }
}

}  // namespace
}  // namespace oddsweep
