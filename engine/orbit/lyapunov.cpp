// Benettin's largest Lyapunov exponent, the return map and the drift rate (lyapunov.hpp has
// the equations).
#include "lyapunov.hpp"

#include "error.hpp"
#include "stop.hpp"

#include <boost/math/distributions/students_t.hpp>

#include <cmath>
#include <numeric>

namespace oddsweep {

namespace {

/// The golden angle (rad): cos(1 + k g) over the components is a start vector with no special
/// relation to any model's coordinates (no component zero, none repeated).
constexpr double kGoldenAngle = 2.399963229728653;

Eigen::VectorXd rhs_at(const Model& model, double t, const Eigen::VectorXd& x) {
  Eigen::VectorXd f(x.size());
  model.rhs(t, {x.data(), static_cast<std::size_t>(x.size())},
            {f.data(), static_cast<std::size_t>(f.size())});
  return f;
}

/// v with the span of `directions` taken out (modified Gram-Schmidt, each direction and then v
/// orthogonalised twice); a direction that vanishes (f at rest) or that the others span adds
/// nothing.
void remove_span(const std::vector<Eigen::VectorXd>& directions, Eigen::Ref<Eigen::VectorXd> v) {
  std::vector<Eigen::VectorXd> basis;
  for (Eigen::VectorXd d : directions) {
    const double size = d.norm();
    for (int pass = 0; pass < 2; ++pass) {
      for (const Eigen::VectorXd& e : basis) d -= e.dot(d) * e;
    }
    if (size > 0 && d.norm() > 1e-10 * size) basis.push_back(d / d.norm());
  }
  for (int pass = 0; pass < 2; ++pass) {
    for (const Eigen::VectorXd& e : basis) v -= e.dot(v) * e;
  }
}

/// The generators on the motion of `symmetries` at x.
std::vector<Eigen::VectorXd> generators(std::span<const OrbitSymmetry> symmetries,
                                        const Eigen::VectorXd& x, Eigen::Index motion) {
  std::vector<Eigen::VectorXd> out;
  for (const OrbitSymmetry& g : symmetries) out.push_back(symmetry_tangent(g, x).head(motion));
  return out;
}

/// The section's value at (t, y): the hyperplane's signed distance or the series' column less
/// its level.
class SectionValue {
 public:
  SectionValue(const Model& model, const Section& section, std::size_t series_width)
      : model_(model), section_(section), row_(series_width) {}

  void anchor(const Eigen::VectorXd& point, const Eigen::VectorXd& normal) {
    point_ = point;
    normal_ = normal;
  }
  bool usable() const { return !section_.hyperplane || normal_.norm() > 0; }

  double operator()(double t, const Eigen::VectorXd& y) {
    if (section_.hyperplane) return normal_.dot(y.head(normal_.size()) - point_);
    model_.series(t, {y.data(), static_cast<std::size_t>(y.size())}, row_);
    return row_[section_.column] - section_.level;
  }

 private:
  const Model& model_;
  const Section& section_;
  std::vector<double> row_;
  Eigen::VectorXd point_, normal_;
};

/// The sample before the next, for locating a crossing between them.
struct Sample {
  double t = 0;
  Eigen::VectorXd x, f;
  double value = kNaN;
};

/// The cubic Hermite interpolant between samples a and b at fraction s of the step.
Eigen::VectorXd hermite(const Sample& a, const Sample& b, double s) {
  const double h = b.t - a.t, s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * a.x + (s3 - 2 * s2 + s) * h * a.f + (3 * s2 - 2 * s3) * b.x +
         (s3 - s2) * h * b.f;
}

}  // namespace

BatchMean batch_mean(std::vector<double> batches, double confidence) {
  BatchMean out;
  const auto count = static_cast<double>(batches.size());
  out.batches = std::move(batches);
  if (count < 2) return out;
  out.mean = std::accumulate(out.batches.begin(), out.batches.end(), 0.0) / count;
  double squares = 0;
  for (double b : out.batches) squares += (b - out.mean) * (b - out.mean);
  out.standard_error = std::sqrt(squares / (count - 1) / count);
  const boost::math::students_t_distribution<double> student(count - 1);
  const double t = boost::math::quantile(student, (1 + confidence) / 2);
  out.lower = out.mean - t * out.standard_error;
  out.upper = out.mean + t * out.standard_error;
  return out;
}

Lyapunov largest_lyapunov(const Model& model, const LyapunovSettings& settings,
                          std::span<const OrbitSymmetry> projected, const OrbitSymmetry* rate) {
  Lyapunov out;
  const std::size_t n = model.state_size();
  const auto m = static_cast<Eigen::Index>(n - model.quadratures());
  if (n == 0 || m == 0) {
    out.reason = "a Lyapunov exponent needs a model with a state";
    return out;
  }
  const double tau = settings.renormalise;
  const long intervals = std::lround(settings.duration / tau);
  const long per_batch = intervals / settings.batches;
  try {
    Flow flow(model, settings.flow, 1);
    Eigen::VectorXd x(static_cast<Eigen::Index>(n)), end;
    model.initial_state({x.data(), n});
    Eigen::MatrixXd v = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 1), carried;
    for (Eigen::Index i = 0; i < m; ++i) v(i, 0) = std::cos(1 + kGoldenAngle * double(i));
    double t = 0;
    // v less its quadratures and the projected directions (the header's quotient), normalised.
    const auto renormalise = [&]() {
      v.col(0).tail(static_cast<Eigen::Index>(n) - m).setZero();
      std::vector<Eigen::VectorXd> directions = generators(projected, x, m);
      if (settings.project_time) directions.push_back(rhs_at(model, t, x).head(m));
      remove_span(directions, v.col(0).head(m));
      const double size = v.col(0).head(m).norm();
      if (!(size > 0) || !std::isfinite(size)) {
        throw IntegrationError("the tangent vector " +
                               std::string(size > 0 ? "overflowed" : "vanished") +
                               " at t = " + std::to_string(t));
      }
      v /= size;
      return size;
    };
    renormalise();
    const std::function<void(std::size_t, double, std::span<const double>)> ignore =
        [](std::size_t, double, std::span<const double>) {};
    // The transient, in steps of at most tau: v turns onto the leading direction.
    const auto pieces = static_cast<long>(std::ceil(settings.transient / tau - 1e-9));
    for (long k = 0; k < pieces; ++k) {
      if (stop_requested()) throw Interrupted("stopped during a Lyapunov exponent");
      const double h = settings.transient / static_cast<double>(pieces);
      flow.carry({x.data(), n}, t, h, v, {}, ignore, end, carried);
      x = end;
      v = carried;
      t = settings.transient * static_cast<double>(k + 1) / static_cast<double>(pieces);
      renormalise();
    }

    // The section through the state after the transient, and the drift coordinate.
    // Its normal is f less the symmetries' generators: a state moved along them crosses where
    // it did (exactly for a translation).
    SectionValue section(model, settings.section, settings.section.width);
    Eigen::VectorXd normal = rhs_at(model, t, x).head(m);
    std::vector<Eigen::VectorXd> moved = generators(projected, x, m);
    if (rate != nullptr) moved.push_back(symmetry_tangent(*rate, x).head(m));
    remove_span(moved, normal);
    section.anchor(x.head(m), normal);
    Eigen::VectorXd generator;
    const auto coordinate = [&](const Eigen::VectorXd& y) {
      return generator.dot(y.head(m)) / generator.squaredNorm();
    };
    if (rate != nullptr) generator = symmetry_tangent(*rate, x).head(m);
    std::vector<double> marks;  // c(x) at each batch boundary
    if (rate != nullptr) marks.push_back(coordinate(x));
    std::vector<Eigen::VectorXd> crossings;
    Sample previous{t, x, rhs_at(model, t, x), section(t, x)};
    const auto observe = [&](double at, const Eigen::VectorXd& y) {
      Sample next{at, y, rhs_at(model, at, y), section(at, y)};
      const int d = settings.section.direction;
      if (section.usable() && d * previous.value < 0 && d * next.value >= 0) {
        double lo = 0, hi = 1;
        for (int i = 0; i < 60; ++i) {
          const double mid = (lo + hi) / 2;
          const double value =
              section(previous.t + mid * (at - previous.t), hermite(previous, next, mid));
          (d * value < 0 ? lo : hi) = mid;
        }
        const double s = (lo + hi) / 2;
        crossings.push_back(hermite(previous, next, s));
        out.crossing_times.push_back(previous.t + s * (at - previous.t));
        if (rate != nullptr) out.crossing_drift.push_back(coordinate(crossings.back()));
      }
      previous = std::move(next);
    };
    const std::function<void(std::size_t, double, std::span<const double>)> visit =
        [&](std::size_t, double at, std::span<const double> y) {
          observe(at, Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(n)));
        };

    std::vector<double> logs;
    logs.reserve(static_cast<std::size_t>(intervals));
    std::vector<double> times;
    for (long k = 0; k < intervals; ++k) {
      if (stop_requested()) throw Interrupted("stopped during a Lyapunov exponent");
      const double start = settings.transient + tau * static_cast<double>(k);
      const double stop = settings.transient + tau * static_cast<double>(k + 1);
      times.clear();
      for (long j = 1;; ++j) {
        const double at = start + settings.sample_dt * static_cast<double>(j);
        if (at >= stop - 1e-9 * settings.sample_dt) break;
        times.push_back(at);
      }
      flow.carry({x.data(), n}, t, stop - t, v, times, visit, end, carried);
      x = end;
      v = carried;
      t = stop;
      observe(t, x);
      logs.push_back(std::log(renormalise()));
      if (rate != nullptr && (k + 1) % per_batch == 0) marks.push_back(coordinate(x));
    }
    out.intervals = intervals;
    const double batch_time = tau * static_cast<double>(per_batch);
    std::vector<double> exponents;
    for (int b = 0; b < settings.batches; ++b) {
      const auto first = logs.begin() + b * per_batch;
      exponents.push_back(std::accumulate(first, first + per_batch, 0.0) / batch_time);
    }
    out.exponent = batch_mean(std::move(exponents), settings.confidence);
    if (rate != nullptr) {
      const Eigen::VectorXd at_end = symmetry_tangent(*rate, x).head(m);
      if ((at_end - generator).norm() > 1e-6 * generator.norm()) {
        out.rate_reason = "symmetry '" + rate->name +
                          "' is no translation (its generator changes with the state): it has "
                          "no coordinate whose rate is the drift";
      } else {
        std::vector<double> rates;
        for (std::size_t b = 0; b + 1 < marks.size(); ++b) {
          rates.push_back((marks[b + 1] - marks[b]) / batch_time);
        }
        out.rate = batch_mean(std::move(rates), settings.confidence);
      }
    }
    out.crossing_states.resize(static_cast<Eigen::Index>(crossings.size()),
                               static_cast<Eigen::Index>(n));
    for (std::size_t c = 0; c < crossings.size(); ++c) {
      out.crossing_states.row(static_cast<Eigen::Index>(c)) = crossings[c].transpose();
    }
    out.steps = flow.steps();
    out.ok = true;
  } catch (const Interrupted&) {
    throw;
  } catch (const Error& e) {
    out.reason = e.what();
  }
  return out;
}

}  // namespace oddsweep
