// Seeds from the Hopf mode (hopf_seed.hpp has the method).
#include "hopf_seed.hpp"

#include "error.hpp"
#include "hopf.hpp"
#include "search.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <optional>

namespace oddsweep {

namespace {

/// The scan of a degenerate mode's growth: r = s 2^k for |k| <= kScanDoublings.
constexpr int kScanDoublings = 30;
/// Bisection of the growth's zero in log r until the bracket's ratio is within 1 + this.
constexpr double kRadiusTolerance = 1e-3;

}  // namespace

OrbitSeed hopf_cycle_seed(const Eigen::VectorXd& rest, const Eigen::VectorXcd& q, double frequency,
                          double r, std::size_t shifts) {
  OrbitSeed seed;
  seed.state = rest + 2 * r * q.real();
  seed.period = 2 * std::numbers::pi / frequency;
  seed.shifts.assign(shifts, 0.0);
  seed.source = "hopf";
  seed.curve = [rest, q, frequency, r](double t) -> Eigen::VectorXd {
    return rest + 2 * r * (q * std::polar(1.0, frequency * t)).real();
  };
  return seed;
}

OrbitSeed job_hopf_seed(const Model& model, const FlowSettings& flow, std::size_t shifts,
                        std::string& why) {
  const std::optional<Linearisation> lin = model.linearisation();
  if (!lin || lin->rest_state.size() != static_cast<Eigen::Index>(model.state_size())) {
    why = "seed: hopf needs the model's linearisation at a rest state, and it gives none";
    return {};
  }
  HopfNormalForm form;
  double sigma = 0;
  try {
    const LeadingMode mode = leading_mode(*lin);
    if (!mode.complex_pair) {
      why = "the rest state's leading mode is real: no Hopf cycle to seed";
      return {};
    }
    sigma = mode.growth_rate;
    form = hopf_normal_form(model, *lin, mode.eigenvalue, mode.eigenvector);
  } catch (const SearchError& e) {
    why = std::string("no Hopf mode at the rest state: ") + e.what();
    return {};
  }
  const double omega = form.eigenvalue.imag();
  if (form.criticality == Criticality::supercritical ||
      form.criticality == Criticality::subcritical) {
    const double r2 = -sigma / form.c1.real();
    if (!(r2 > 0)) {
      why = std::string("no cycle from the amplitude law r^2 = -sigma / Re(c1) = ") +
            std::to_string(r2) + " (" + criticality_name(form.criticality) + ", growth rate " +
            std::to_string(sigma) + " 1/s)";
      return {};
    }
    return hopf_cycle_seed(lin->rest_state, form.q, omega, std::sqrt(r2), shifts);
  }
  if (form.criticality != Criticality::degenerate) {
    why = "no normal form at the rest state: " + form.message;
    return {};
  }
  // Degenerate: the zero of the mode's growth over a period (hopf_seed.hpp).
  const Eigen::VectorXd& rest = lin->rest_state;
  const double period = 2 * std::numbers::pi / omega;
  Flow shots(model, flow, 0);
  const auto growth = [&](double r) {
    const Eigen::VectorXd x = rest + 2 * r * form.q.real();
    Eigen::VectorXd end;
    shots.shoot({x.data(), static_cast<std::size_t>(x.size())}, period, end, nullptr);
    return std::log(std::abs(form.p.dot((end - rest).cast<std::complex<double>>())) / r);
  };
  const double scale = 1 + rest.lpNorm<Eigen::Infinity>();
  double low = scale * std::ldexp(1.0, -kScanDoublings), g_low = kNaN;
  try {
    g_low = growth(low);
    for (int k = -kScanDoublings + 1; k <= kScanDoublings; ++k) {
      double high = scale * std::ldexp(1.0, k);
      const double g_high = growth(high);
      if ((g_low > 0) != (g_high > 0)) {
        while (high / low > 1 + kRadiusTolerance) {
          const double middle = std::sqrt(low * high), g = growth(middle);
          ((g > 0) == (g_low > 0) ? low : high) = middle;
        }
        return hopf_cycle_seed(rest, form.q, omega, std::sqrt(low * high), shifts);
      }
      low = high;
      g_low = g_high;
    }
  } catch (const IntegrationError& e) {
    why = "degenerate Hopf mode: its growth over a period did not change sign up to r = " +
          std::to_string(low) + ", where a shot failed: " + e.what();
    return {};
  }
  why = "degenerate Hopf mode: its growth over a period has one sign (" +
        std::string(g_low > 0 ? "growing" : "decaying") + ") for every r in [" +
        std::to_string(scale * std::ldexp(1.0, -kScanDoublings)) + ", " + std::to_string(low) +
        "]: no cycle to seed";
  return {};
}

}  // namespace oddsweep
