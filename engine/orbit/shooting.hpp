// The shooting system of orbit.hpp at one model instance: what converge_orbit's Newton and the
// branch's corrector (branch.cpp) both evaluate. z = (x0 on the motion, T, the symmetries'
// shifts); the phase conditions refer to `reference`, whose quadratures every shot starts from.
#pragma once

#include "error.hpp"
#include "flow.hpp"
#include "orbit.hpp"

#include <Eigen/Core>
#include <Eigen/QR>

#include <complex>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

/// One evaluation of the shooting system at z: the residual and, when asked, its matrix.
struct Shot {
  Eigen::VectorXd residual;   ///< r, the phase conditions, the invariants' levels
  Eigen::MatrixXd matrix;     ///< d(residual)/dz, equations() x unknowns()
  Eigen::MatrixXd monodromy;  ///< Dg(-s) Phi on the motion
  double norm = kInfinity;    ///< max |r|
};

class Shooting {
 public:
  Shooting(const Model& model, const OrbitSettings& settings,
           std::span<const OrbitSymmetry> symmetries, const Eigen::VectorXd& reference,
           std::span<const OrbitInvariant> invariants = {}, const DiscreteSymmetry& discrete = {});

  Eigen::Index motion() const { return m_; }
  Eigen::Index unknowns() const { return m_ + 1 + k_; }
  /// The residual's rows: r, the phase conditions, one per invariant.
  Eigen::Index equations() const {
    return unknowns() + static_cast<Eigen::Index>(invariants_.size());
  }
  long steps() const { return flow_.steps(); }

  /// x0 with the motion of z and the reference's quadratures.
  Eigen::VectorXd start(const Eigen::VectorXd& z) const;
  /// The system at z; throws IntegrationError when a shot fails.
  Shot evaluate(const Eigen::VectorXd& z, bool with_matrix);
  /// The matrix's rows below the closing block (phase conditions, invariants) at z: exact and
  /// without a shot, for a corrector that updates the closing block's rows by secants.
  Eigen::MatrixXd conditions(const Eigen::VectorXd& z) const;

  /// Relative step of the monodromy by differences of the flow: the central difference's
  /// error balances truncation (h^2) and the integration's error (rtol / h).
  static constexpr double kDifferenceStep = 1e-5;

 private:
  const Model& model_;
  const OrbitSettings& settings_;
  std::span<const OrbitSymmetry> symmetries_;
  DiscreteSymmetry discrete_;
  Eigen::Index n_, m_, k_;
  Flow flow_;
  Eigen::VectorXd reference_, reference_rhs_;
  std::vector<Eigen::VectorXd> tangents_;
  std::span<const OrbitInvariant> invariants_;
  std::vector<double> levels_;  ///< H_c(reference)
};

/// The multipliers (descending modulus), the `trivial` ones closest to 1 and the verdict of
/// `orbit` from its monodromy matrix.
void classify(Orbit& orbit, int trivial, double margin);
/// The same with the monodromy's eigenvalues given (a product of segments' blocks:
/// multiple_shooting.hpp).
void classify(Orbit& orbit, const Eigen::VectorXcd& eigenvalues, int trivial, double margin);
/// The multipliers classify flagged trivial, in their order.
std::vector<std::complex<double>> flagged_trivial(const Orbit& orbit);

/// The end of a converged Newton solve, with orbit.state, period, shifts and monodromy set: an
/// equilibrium where |f(x0)| T vanishes (no shift, no roll), else converged and classified by
/// `eigenvalues` (empty: the monodromy's).
void conclude_orbit(const Model& model, const OrbitSettings& settings, int trivial,
                    const DiscreteSymmetry& discrete, const Eigen::VectorXcd& eigenvalues,
                    Orbit& orbit);

/// Runs `solve` (a Newton solve filling `orbit`), recording a failure of the integrator or
/// of the model in orbit.status and reason: a job without a cycle is a result.
template <typename Solve>
void solve_recording_failure(Orbit& orbit, Solve&& solve) {
  try {
    solve();
  } catch (const IntegrationError& e) {
    orbit.status = OrbitStatus::integration_failed;
    orbit.reason = e.what();
  } catch (const ModelError& e) {
    orbit.status = OrbitStatus::integration_failed;
    orbit.reason = std::string("the model failed: ") + e.what();
  }
}

/// The complete orthogonal decomposition the Newton steps solve with (its rank threshold
/// orbit.cpp's: the rows of conserved quantities are dependent).
Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> least_squares(
    const Eigen::MatrixXd& matrix);

/// The least-squares step of least norm of matrix * step = -residual (orbit.hpp: a conserved
/// quantity makes the rows dependent).
Eigen::VectorXd newton_step(const Eigen::MatrixXd& matrix, const Eigen::VectorXd& residual);

}  // namespace oddsweep
