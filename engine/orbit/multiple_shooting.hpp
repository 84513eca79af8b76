// Multiple shooting: the orbit of orbit.hpp cut into m segments of T/m each, for the orbits one
// shot cannot converge. A cycle whose nontrivial multiplier is Lambda amplifies an error of the
// seed, and the integration's own error, by up to Lambda over one shot: with rtol 1e-10 and
// Lambda = 1e6 the residual x(T) - x(0) cannot fall below the tolerance, and a seed a little
// off the cycle leaves it within the period. Over a segment the growth is Lambda^(1/m).
//
// The unknowns are z = (x_0, ..., x_{m-1} on the motion, T, s). The first segment carries the
// pull-back P = G^-k g(-s) of the closing: since P commutes with the flow, the pulled-back
// solution y(t) = P phi_t(x_0) runs from y(T/m) to y(T) = x_0, so
//
//     r_0     = P phi_{T/m}(x_0) - x_1                        (the segment from x_0, pulled back)
//     r_i     = phi_{T/m}(x_i) - x_{i+1},   i = 1 .. m-2      (continuity)
//     r_{m-1} = phi_{T/m}(x_{m-1}) - x_0                      (closure)
//     f(x_ref) . (x_0 - x_ref) = 0,  t_j(x_ref) . (x_0 - x_ref) = 0,  H_c(x_0) = h_c
//
// with orbit.hpp's phase conditions and levels on x_0. Its matrix is block bidiagonal, closed
// by the corner block -I (columns x_0, ..., x_{m-1}, T, s):
//
//     [ D Phi_0  -I                       D f_0 / m      dP/ds ]
//     [          Phi_1   -I                 f_1 / m      0     ]
//     [                  ...     ...                           ]
//     [ -I                       Phi_{m-1}  f_{m-1} / m  0     ]
//     [ conditions on x_0                   0            0     ]
//
// Phi_i = d phi_{T/m} / dx at x_i (CVODES sensitivities, flow.hpp), f_i = f(phi_{T/m}(x_i)), D
// the derivative of P. The first segment is single shooting's Shooting (shooting.hpp) over
// T/m with the symmetries, conditions and invariants: its residual P phi(x_0) - x_0 and
// matrix give r_0 and the condition rows as they are; the others are a Shooting without
// symmetries. With m = 1 the system is single shooting's. A branch of cycles (branch.hpp)
// corrects its points on the same system (Segments), the parameter one more unknown. Newton
// forms the matrix at every iterate (the segments' shots with sensitivities integrate one
// period, as one single shot does) and solves it in least squares as single shooting does
// (complete orthogonal decomposition: a conserved quantity makes the rows dependent); a step
// that does not reduce max |r| is halved. The solve is dense, O((m (n - q))^3) per iteration,
// and so is the eigenvalue problem of the cyclic matrix below: the block structure is not
// exploited (a structured QR of the bidiagonal blocks would be O(m (n - q)^3)), which matters
// only when m (n - q) reaches the hundreds.
//
// The segments start from the seed's curve, x_i = x(i T / m), where it has one and the
// closing has no pull-back (a Hopf seed's ellipse); else from the flow: x_1 = P phi_{T/m}(x_0)
// and on (a transient's seed lies near a stable cycle, which the flow follows).
//
// Monodromy and multipliers. M = Phi_{m-1} ... Phi_1 D Phi_0 = D Phi(T) (P commutes with the
// flow), single shooting's matrix; it is stored as that product. Its eigenvalues are found
// without forming it, from the cyclic block matrix of the segments (product_eigenvalues): a
// strongly unstable orbit makes the product's entries ~Lambda, and its small eigenvalues (the
// trivial 1 among them) lose Lambda times the segments' relative errors (rounding and the
// integration's), while C's entries and errors are the segments' own, ~Lambda^(1/m).
#pragma once

#include "orbit.hpp"
#include "shooting.hpp"

#include <Eigen/Core>

#include <optional>
#include <span>
#include <vector>

namespace oddsweep {

/// The system above at one model instance over settings.segments segments: what
/// converge_orbit_segments' Newton and the branch's corrector (branch.cpp) evaluate. With one
/// segment it is single shooting's Shooting as it is, to the bit (no segments to add up).
class Segments {
 public:
  Segments(const Model& model, const OrbitSettings& settings,
           std::span<const OrbitSymmetry> symmetries, const Eigen::VectorXd& reference,
           std::span<const OrbitInvariant> invariants = {}, const DiscreteSymmetry& discrete = {});

  int count() const { return count_; }
  Eigen::Index motion() const { return mo_; }
  /// The rows r_0 .. r_{m-1}, m (n - q) of them: also T's index in z.
  Eigen::Index closing() const { return count_ * mo_; }
  Eigen::Index unknowns() const { return closing() + 1 + k_; }
  Eigen::Index equations() const { return closing() + conditions_; }
  long steps() const { return first_.steps() + (rest_ ? rest_->steps() : 0); }
  /// x_0 with the reference's quadratures.
  Eigen::VectorXd start(const Eigen::VectorXd& z) const { return first_.start(z.head(mo_)); }
  double period(const Eigen::VectorXd& z) const { return z(closing()); }

  /// z from a seed: the segments' starts from its curve or its flow (this header). Throws
  /// IntegrationError when the flow fails.
  Eigen::VectorXd unknowns_from(const OrbitSeed& seed);

  struct Result {
    Eigen::VectorXd residual;
    Eigen::MatrixXd matrix;
    std::vector<Eigen::MatrixXd> blocks;  ///< D Phi_0, Phi_1, ..., Phi_{m-1}
    double norm = kInfinity;              ///< max |r_i| over the segments
  };
  /// The system at z; throws IntegrationError when a shot fails.
  Result evaluate(const Eigen::VectorXd& z, bool with_matrix);
  /// The matrix's rows below the closing ones (on x_0: phase conditions, invariants) at z,
  /// exact and without a shot (Shooting::conditions).
  Eigen::MatrixXd conditions(const Eigen::VectorXd& z) const;

 private:
  /// The first segment's unknowns (x_0, T/m, s).
  Eigen::VectorXd first(const Eigen::VectorXd& z) const;

  const Model& model_;
  const OrbitSettings& settings_;
  bool pulled_back_;  ///< the closing has a pull-back (symmetries or a discrete power)
  int count_;
  Shooting first_;
  std::optional<Shooting> rest_;  ///< the segments after the first (none with one)
  Eigen::Index mo_, k_, conditions_;
};

/// converge_orbit's result by multiple shooting over settings.segments (>= 1) segments.
/// Never throws for a failure of the solve or of an integration (the status and reason).
/// `unknowns`, where given, receives the converged z (x_0, ..., x_{m-1}, T, s): a branch's
/// start (branch.cpp).
Orbit converge_orbit_segments(const Model& model, const OrbitSeed& seed,
                              const OrbitSettings& settings,
                              std::span<const OrbitSymmetry> symmetries, int trivial,
                              std::span<const OrbitInvariant> invariants,
                              const DiscreteSymmetry& discrete,
                              Eigen::VectorXd* unknowns = nullptr);

/// The monodromy B_{m-1} ... B_1 B_0 of the segments' blocks (one block: itself).
Eigen::MatrixXd segments_monodromy(std::span<const Eigen::MatrixXd> blocks);

/// orbit.monodromy set to the blocks' product and the orbit classified (classify, shooting.hpp)
/// by product_eigenvalues, or by the product's own where those do not converge or there is
/// one block.
void classify_segments(Orbit& orbit, std::span<const Eigen::MatrixXd> blocks, int trivial,
                       double margin);

/// The eigenvalues of the product B_{m-1} ... B_1 B_0 of square blocks of one size, from those
/// of the cyclic block matrix
///
///     C = [ 0    0    ...  B_{m-1} ]
///         [ B_0  0    ...  0       ]
///         [ 0    B_1  ...  0       ]      (C v = lambda v: B_{m-1} ... B_0 v_0 = lambda^m v_0)
///         [ ...       B_{m-2}  0   ]
///
/// whose eigenvalues are the m-th roots mu^(1/m) e^(2 pi i l / m) of each eigenvalue mu of the
/// product. Of each such set exactly one is taken, in exact arithmetic: the root with
/// |arg| < pi / (2m), or, with pi / (2m) <= |arg| <= 3 pi / (2m), the one with a positive
/// imaginary part (mu's two roots there lie on either side of the real axis, and its other
/// roots beyond 3 pi / (2m)); its m-th power is mu. Where rounding at a boundary gives another
/// count than the blocks' size, the eigenvalues of the product formed. Empty when the
/// eigenvalue iteration does not converge.
Eigen::VectorXcd product_eigenvalues(std::span<const Eigen::MatrixXd> blocks);

}  // namespace oddsweep
