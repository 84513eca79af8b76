// The first Lyapunov coefficient (hopf.hpp).
//
// Formula (Kuznetsov, Elements of Applied Bifurcation Theory, 3rd ed., eq. (3.20) and section
// 5.4): with x = x0 + u, rhs(x0 + u) = A u + B(u, u)/2 + C(u, u, u)/6 + O(|u|^4), B and C
// the symmetric second and third derivatives, A q = i omega q, A^T p = -i omega p,
// <p, q> = p^H q = 1 and <q, q> = 1,
//
//     c1 = 1/2 <p, C(q, q, conj q)> - <p, B(q, A^-1 B(q, conj q))>
//          + 1/2 <p, B(conj q, (2 i omega - A)^-1 B(q, q))>,      l1 = Re(c1) / omega.
//
// The second term is the quadratic correction of the centre manifold along the mean (h11),
// the third along the second harmonic (h20).
//
// Zero modes. A free body (rigid translations and rotations) or a quadrature integrated with
// the motion makes A singular: 0 is an eigenvalue, with Jordan blocks for rigid motions. The
// model declares those directions (lin.zero_modes, spanning the generalised eigenspace E0 of
// 0). A B(q, conj q) with a component in E0 drives a drift along it (the body turns, a
// quadrature grows) that does not feed back into the deformation, so h11 is solved on the
// complementary invariant subspace: B(q, conj q) is split as Z alpha + (the rest) along E0 and
// the span of the other eigenvectors, and A s = (the rest) is solved by a complete orthogonal
// decomposition (its minimum-norm solution; a remaining component in the kernel of A, a
// symmetry direction, changes B(q, .) only by terms orthogonal to p). p is orthogonal to E0
// by itself (a left eigenvector of i omega is orthogonal to every right generalised
// eigenvector of another eigenvalue). The components of h11 along E0 are then fixed by the
// quantities the model declares conserved (lin.conserved_*): C_k(x) = C_k(x0) at order |z|^2
// gives G_k h11 = conj(q)^T H_k q, met by the minimum-norm combination of zero modes (a free
// body's mean rotation against its deformation wave, which feeds back through inertia).
//
// The drift. What is left along E0 of the mean velocity, D |z|^2 with D = (the E0 part of
// B(q, conj q)) - A (the zero-mode part of h11), moves the cycle along a symmetry direction
// (a free wheel turns steadily on its cycle). Along a direction on which the rhs depends
// (B(zeta, .) != 0: a rotation) the deformation wave is then carried with the turning body,
// and the eigenvector fixed in the state's coordinates falls behind it; in the frame that
// turns with the body, y = R(phi)^-1 x, the motion is y' = F(y) - phi' L y (L the symmetry's
// generator, phi' = D |z|^2 on average), which adds -<p, L_D q> to c1. The engine does not know
// L, but equivariance, F(R x) = R F(x), gives B(L x0, .) = L A - A L, hence
// (i omega - A) L_D q = B(D, q): L_D q = s + gamma q with (i omega - A) s = B(D, q),
// p^H s = 0 (a bordered system), and gamma undetermined by the rhs. A symmetry that acts on
// the state by isometries (rotations of positions and velocities, shifts of angles) keeps
// |q|, so Re(q^H L_D q) = 0 fixes Re(gamma) = -Re(q^H s): Re(c1) gains Re(q^H s). Im(gamma),
// the phase the turning adds to the wave, is not fixed by the rhs: Im(c1) leaves it out (the
// criticality and the amplitude law need Re(c1) only). Directions the rhs does not depend on
// (quadratures, translations) give B(zeta, .) = 0 and no term.
//
// Finite differences, along unit directions u (B(x, y) and C by homogeneity and polarisation):
//     B(u, u)    = [F(x0 + h u) + F(x0 - h u) - 2 F(x0)] / h^2,
//     C(u, u, u) = [F(x0 + 2h u) - 2 F(x0 + h u) + 2 F(x0 - h u) - F(x0 - 2h u)] / (2 h^3),
//     B(a, b) = [B(a+b, a+b) - B(a-b, a-b)] / 4,
//     C(a, a, b) = [C3(a+b) - C3(a-b) - 2 C3(b)] / 6,  C(a, b, b) = [C3(a+b) + C3(a-b) - 2 C3(a)] /
//     6,
// with q = a + i b (phase chosen so that a . b = 0). Both are exact for polynomials of degree
// 3 up to rounding; their truncation errors are O(h^2) otherwise. c1 is computed at the steps
// h_k = kFirstStep 2^-k and the one where two successive values agree best is kept, their
// difference being its error estimate (floored at the rounding error of the third difference
// along the critical plane, kRoundingFactor eps |p| omega / h^2; rounding inside the rhs, as of
// positions far from 0, shows in the differences themselves). A rhs that is exactly linear near x0
// gives c1 = 0 at every small step: l1 = 0 within its error is reported as a degenerate Hopf point,
// never as a sign.
#include "hopf.hpp"

#include "eigen_decomposition.hpp"
#include "error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

namespace oddsweep {

namespace {

constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
/// Largest difference step along a unit direction of the state, and the number of halvings.
constexpr double kFirstStep = 0.2;
constexpr int kSteps = 18;
/// The rounding error of the third difference is about eps |F| / h^3 with |F| ~ omega 2h
/// along the critical plane: the floor of the error estimate.
constexpr double kRoundingFactor = 10.0;
/// |l1| <= kDegenerate x (its error): the sign is not determined.
constexpr double kDegenerate = 2.0;
/// The zero-mode eigenvalues must be this much smaller than every other eigenvalue.
constexpr double kZeroSeparation = 0.1;

using Vector = Eigen::VectorXd;
using CVector = Eigen::VectorXcd;

/// Directional differences of the rhs at x0 with step h.
class Differences {
 public:
  Differences(const Model& model, const Vector& x0, double h)
      : model_(model), x0_(x0), h_(h), x_(x0.size()), f_(x0.size()) {
    f0_ = at(Vector::Zero(x0.size()));
  }

  /// B(u, u).
  Vector second(const Vector& u) {
    const double n = u.norm();
    if (n == 0) return Vector::Zero(u.size());
    const Vector v = u / n;
    return (at(h_ * v) + at(-h_ * v) - 2 * f0_) * (n * n / (h_ * h_));
  }
  /// C(u, u, u).
  Vector third(const Vector& u) {
    const double n = u.norm();
    if (n == 0) return Vector::Zero(u.size());
    const Vector v = u / n;
    return (at(2 * h_ * v) - 2 * at(h_ * v) + 2 * at(-h_ * v) - at(-2 * h_ * v)) *
           (n * n * n / (2 * h_ * h_ * h_));
  }
  /// B(x, y), real.
  Vector bilinear(const Vector& x, const Vector& y) {
    const double nx = x.norm(), ny = y.norm();
    if (nx == 0 || ny == 0) return Vector::Zero(x.size());
    const Vector a = x / nx, b = y / ny;
    return (second(a + b) - second(a - b)) * (nx * ny / 4);
  }
  /// B(x, y), complex, by bilinearity.
  CVector bilinear(const CVector& x, const CVector& y) {
    const Vector xr = x.real(), xi = x.imag(), yr = y.real(), yi = y.imag();
    const Vector re = bilinear(xr, yr) - bilinear(xi, yi);
    const Vector im = bilinear(xr, yi) + bilinear(xi, yr);
    return re.cast<std::complex<double>>() + std::complex<double>(0, 1) * im;
  }
  /// C(q, q, conj q) for q = a + i b: C(a,a,a) + C(a,b,b) + i (C(a,a,b) + C(b,b,b)).
  CVector cubic(const Vector& a, const Vector& b) {
    const double na = a.norm(), nb = b.norm();
    Vector re = third(a), im = third(b);
    if (na > 0 && nb > 0) {
      const Vector ua = a / na, ub = b / nb;
      const Vector plus = third(ua + ub), minus = third(ua - ub);
      const Vector aab = (plus - minus - 2 * third(ub)) / 6;  // C(ua, ua, ub)
      const Vector abb = (plus + minus - 2 * third(ua)) / 6;  // C(ua, ub, ub)
      re += abb * (na * nb * nb);
      im += aab * (na * na * nb);
    }
    return re.cast<std::complex<double>>() + std::complex<double>(0, 1) * im;
  }
  int evaluations() const { return evaluations_; }

 private:
  Vector at(const Vector& du) {
    x_ = x0_ + du;
    model_.rhs(0.0, std::span<const double>(x_.data(), static_cast<std::size_t>(x_.size())),
               std::span<double>(f_.data(), static_cast<std::size_t>(f_.size())));
    ++evaluations_;
    return f_;
  }

  const Model& model_;
  const Vector& x0_;
  const double h_;
  Vector x_, f_, f0_;
  int evaluations_ = 0;
};

}  // namespace

std::string criticality_name(Criticality criticality) {
  switch (criticality) {
    case Criticality::supercritical:
      return "supercritical";
    case Criticality::subcritical:
      return "subcritical";
    case Criticality::degenerate:
      return "degenerate";
    case Criticality::not_computed:
      break;
  }
  return "";
}

HopfNormalForm hopf_normal_form(const Model& model, const Linearisation& lin,
                                std::complex<double> lambda, const Eigen::VectorXcd& eigenvector) {
  HopfNormalForm out;
  const Eigen::MatrixXd& A = lin.jacobian;
  const Eigen::Index n = A.rows();
  if (lin.rest_state.size() == 0) {
    out.message =
        "no first Lyapunov coefficient: the model's linearisation names no rest "
        "state of its rhs";
    return out;
  }
  if (A.cols() != n || lin.rest_state.size() != n ||
      static_cast<Eigen::Index>(model.state_size()) != n || eigenvector.size() != n) {
    throw SearchError("hopf: the Jacobian (" + std::to_string(n) + " x " +
                      std::to_string(A.cols()) + "), the rest state (" +
                      std::to_string(lin.rest_state.size()) + "), the eigenvector (" +
                      std::to_string(eigenvector.size()) + ") and the model's state (" +
                      std::to_string(model.state_size()) + ") differ in size");
  }
  if (lambda.imag() == 0.0) throw SearchError("hopf: the critical eigenvalue is real");
  // The member of the pair with omega > 0, its eigenvector of unit norm with Re q . Im q = 0.
  CVector q = lambda.imag() > 0 ? eigenvector : CVector(eigenvector.conjugate());
  if (lambda.imag() < 0) lambda = std::conj(lambda);
  q.normalize();
  q *= std::polar(1.0, -0.5 * std::arg((q.array() * q.array()).sum()));
  const double omega = lambda.imag();
  out.eigenvalue = lambda;
  out.q = q;

  // p: the eigenvector of A^T at conj(lambda), scaled to p^H q = 1.
  const EigenDecomposition left = eigen_decomposition(A.transpose(), true);
  const EigenDecomposition right = eigen_decomposition(A, true);
  if (!left.converged || !right.converged) {
    throw SearchError("hopf: the eigenvalue iteration did not converge");
  }
  Eigen::Index nearest = 0;
  for (Eigen::Index k = 1; k < n; ++k) {
    if (std::abs(left.values(k) - std::conj(lambda)) <
        std::abs(left.values(nearest) - std::conj(lambda))) {
      nearest = k;
    }
  }
  CVector p = left.vectors.col(nearest);
  p /= std::conj(p.dot(q));
  out.p = p;

  // The split along E0 = span(zero_modes) and the other eigenvectors.
  const Eigen::MatrixXd& Z = lin.zero_modes;
  const Eigen::Index m = Z.cols();
  if (m > 0 && Z.rows() != n) {
    throw SearchError("hopf: zero_modes has " + std::to_string(Z.rows()) + " rows for a state of " +
                      std::to_string(n));
  }
  Eigen::PartialPivLU<Eigen::MatrixXcd> split;
  if (m > 0) {
    std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](Eigen::Index i, Eigen::Index j) {
      return std::abs(right.values(i)) < std::abs(right.values(j));
    });
    const double largest_zero = std::abs(right.values(order[static_cast<std::size_t>(m - 1)]));
    const double smallest_other =
        m < n ? std::abs(right.values(order[static_cast<std::size_t>(m)])) : 0.0;
    if (!(largest_zero <= kZeroSeparation * smallest_other)) {
      out.message = "no first Lyapunov coefficient: the " + std::to_string(m) +
                    " declared zero modes do not match the " + std::to_string(m) +
                    " smallest eigenvalues (|lambda| up to " + std::to_string(largest_zero) +
                    ", next " + std::to_string(smallest_other) + ")";
      return out;
    }
    Eigen::MatrixXcd basis(n, n);
    basis.leftCols(m) = Z.cast<std::complex<double>>();
    for (Eigen::Index k = m; k < n; ++k) {
      basis.col(k) = right.vectors.col(order[static_cast<std::size_t>(k)]);
    }
    split.compute(basis);
  }
  const auto off_zero_modes = [&](const CVector& r) -> CVector {
    if (m == 0) return r;
    const CVector coefficients = split.solve(r);
    return r - Z.cast<std::complex<double>>() * coefficients.head(m);
  };
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> mean(A);
  const Eigen::PartialPivLU<Eigen::MatrixXcd> harmonic(std::complex<double>(0, 2 * omega) *
                                                           Eigen::MatrixXcd::Identity(n, n) -
                                                       A.cast<std::complex<double>>());

  // Conserved quantities C_k = C_k(x0) on the cycle: at order |z|^2, G_k h11 = conj(q)^T H_k q
  // (h11 = -w11 of x = x0 + z q + conj(z q) + w11 |z|^2 + ...), met by adding zero modes Z g.
  const Vector a = q.real(), b = q.imag();
  const Eigen::MatrixXd& G = lin.conserved_gradients;
  const auto K = static_cast<Eigen::Index>(lin.conserved_hessians.size());
  if (G.rows() != K || (K > 0 && G.cols() != n)) {
    throw SearchError("hopf: " + std::to_string(G.rows()) + " conserved gradients (of " +
                      std::to_string(G.cols()) + " columns) for " + std::to_string(K) +
                      " Hessians and a state of " + std::to_string(n));
  }
  Vector levels(K);
  for (Eigen::Index k = 0; k < K; ++k) {
    const Eigen::MatrixXd& H = lin.conserved_hessians[static_cast<std::size_t>(k)];
    if (H.rows() != n || H.cols() != n) throw SearchError("hopf: a conserved Hessian is not n x n");
    levels(k) = a.dot(H * a) + b.dot(H * b);
  }
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> drift(
      K > 0 && m > 0 ? Eigen::MatrixXd(G * Z) : Eigen::MatrixXd::Zero(1, 1));
  const auto conserving = [&](Vector h11) {
    if (K > 0 && m > 0) h11 += Z * drift.solve(Eigen::MatrixXd(levels - G * h11));
    return h11;
  };

  // The drift's term (file comment): (i omega - A) s = B(D, q) with p^H s = 0, by the bordered
  // system [i omega - A, q; p^H, 0], regular where i omega - A is not.
  Eigen::MatrixXcd bordered = Eigen::MatrixXcd::Zero(n + 1, n + 1);
  bordered.topLeftCorner(n, n) = std::complex<double>(0, omega) * Eigen::MatrixXcd::Identity(n, n) -
                                 A.cast<std::complex<double>>();
  bordered.topRightCorner(n, 1) = q;
  bordered.bottomLeftCorner(1, n) = p.adjoint();
  const Eigen::PartialPivLU<Eigen::MatrixXcd> resonant(bordered);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> zero_coordinates(
      m > 0 ? Z : Eigen::MatrixXd::Zero(n, 1));

  const auto c1_at = [&](double h, int& evaluations) {
    Differences d(model, lin.rest_state, h);
    // B(q, conj q) is real: its imaginary part is rounding.
    const Vector forcing = d.bilinear(q, CVector(q.conjugate())).real();
    const Vector rest = off_zero_modes(forcing.cast<std::complex<double>>()).real();
    const Vector particular = mean.solve(rest);
    const Vector h11 = conserving(particular);
    const CVector h20 = harmonic.solve(d.bilinear(q, q));
    std::complex<double> c1 = 0.5 * p.dot(d.cubic(a, b)) -
                              p.dot(d.bilinear(q, CVector(h11.cast<std::complex<double>>()))) +
                              0.5 * p.dot(d.bilinear(CVector(q.conjugate()), h20));
    if (m > 0) {
      // D = (the mean velocity along E0 of the cycle) / |z|^2, in zero-mode coordinates.
      const Vector mean_drift =
          zero_coordinates.solve(Vector(forcing - rest - A * (h11 - particular)));
      CVector turned = CVector::Zero(n);
      for (Eigen::Index k = 0; k < m; ++k) {
        if (mean_drift(k) != 0.0) {
          turned += mean_drift(k) * d.bilinear(CVector(Z.col(k).cast<std::complex<double>>()), q);
        }
      }
      Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(n + 1);
      rhs.head(n) = turned;
      const CVector s = resonant.solve(rhs).head(n);
      c1 += q.dot(s).real();
    }
    evaluations += d.evaluations();
    return c1;
  };

  std::vector<double> steps;
  std::vector<std::complex<double>> values;
  for (int k = 0; k < kSteps; ++k) {
    const double h = std::ldexp(kFirstStep, -k);
    const std::complex<double> c1 = c1_at(h, out.rhs_evaluations);
    if (std::isfinite(c1.real()) && std::isfinite(c1.imag())) {
      steps.push_back(h);
      values.push_back(c1);
    }
  }
  if (values.size() < 2) {
    out.message = "no first Lyapunov coefficient: the rhs is not finite near the rest state";
    return out;
  }
  std::size_t best = 0;
  for (std::size_t k = 1; k + 1 < values.size(); ++k) {
    if (std::abs(values[k + 1].real() - values[k].real()) <
        std::abs(values[best + 1].real() - values[best].real())) {
      best = k;
    }
  }
  out.c1 = values[best + 1];
  out.step = steps[best + 1];
  out.l1 = out.c1.real() / omega;
  const double rounding = kRoundingFactor * kEpsilon * p.norm() * omega / (out.step * out.step);
  out.l1_error =
      std::max(std::abs(values[best + 1].real() - values[best].real()), rounding) / omega;
  if (std::abs(out.l1) <= kDegenerate * out.l1_error) {
    out.criticality = Criticality::degenerate;
    out.message =
        "l1 = 0 to within its error: a degenerate Hopf point, whose criticality the "
        "cubic normal form does not decide (a rhs without quadratic and cubic terms "
        "at the rest state, e.g. linear up to a saturation, has l1 = 0 and its cycle "
        "is born at a finite amplitude)";
  } else {
    out.criticality = out.l1 < 0 ? Criticality::supercritical : Criticality::subcritical;
  }
  return out;
}

}  // namespace oddsweep
