// Criticality of a Hopf point: the first Lyapunov coefficient from the model's rhs.
//
// At a Hopf point x0 (rhs(x0) = 0, the Jacobian A has a pair lambda = +-i omega on the
// imaginary axis) the dynamics on the centre manifold reduce to the normal form
//
//     z' = (mu + i omega) z + c1 z |z|^2 + O(|z|^5),   x = x0 + z q + conj(z q) + O(|z|^2),
//
// with A q = i omega q, mu = Re lambda(p) the growth rate at the parameter p. The first
// Lyapunov coefficient l1 = Re(c1) / omega decides the birth of the cycle: l1 < 0
// (supercritical) a small stable cycle for mu > 0, of radius |z|^2 = -mu / Re(c1), so its
// amplitude grows as sqrt(mu / -l1); l1 > 0 (subcritical) an unstable cycle for mu < 0 and a
// jump to a distant attractor past the threshold; l1 = 0 (degenerate) the cubic normal form
// decides nothing: a rhs without quadratic and cubic terms at x0 (piecewise linear, as a
// motor law linear up to saturation) has l1 = 0 exactly.
#pragma once

#include "model.hpp"

#include <complex>
#include <string>

namespace oddsweep {

enum class Criticality {
  not_computed,   ///< not a Hopf point, or the model gives no rest state of its rhs
  supercritical,  ///< l1 < 0
  subcritical,    ///< l1 > 0
  degenerate,     ///< l1 = 0 to within its numerical error
};

/// "supercritical", "subcritical", "degenerate", or "" for not_computed.
std::string criticality_name(Criticality criticality);

struct HopfNormalForm {
  Criticality criticality = Criticality::not_computed;
  std::string message;              ///< why not computed, or what degenerate means here
  std::complex<double> eigenvalue;  ///< the critical eigenvalue mu + i omega, omega > 0
  Eigen::VectorXcd q;               ///< A q = lambda q, q^H q = 1, Re q orthogonal to Im q
  Eigen::VectorXcd p;               ///< A^T p = conj(lambda) p, p^H q = 1
  /// The cubic coefficient of the normal form, 1/(s [x]^2). With a drift along a symmetry
  /// (hopf.cpp, "The drift") its imaginary part leaves out the phase the drift adds.
  std::complex<double> c1;
  double l1 = 0;        ///< Re(c1) / omega (Kuznetsov's normalisation), 1/[x]^2
  double l1_error = 0;  ///< estimated error of l1 (finite differences)
  double step = 0;      ///< the difference step along the unit directions used
  int rhs_evaluations = 0;
};

/// The normal form of `model` at the Hopf point of its linearisation `lin` (lin.rest_state
/// must be set; lin.zero_modes must span the generalised eigenspace of the eigenvalue 0, as
/// for rigid motions and quadratures that nothing depends on; a zero mode the rhs depends on,
/// as a rotation, must be the orbit of a symmetry acting on the state by isometries, whose
/// steady drift on the cycle enters c1: hopf.cpp, "The drift"). `lambda` is the critical
/// eigenvalue (either of the pair) and `eigenvector` one of its eigenvectors, as leading_mode
/// reports them. The second and third derivatives of rhs() are taken by central differences
/// along the critical directions, the step chosen where successive halvings agree best.
/// Throws SearchError for a malformed linearisation.
HopfNormalForm hopf_normal_form(const Model& model, const Linearisation& lin,
                                std::complex<double> lambda, const Eigen::VectorXcd& eigenvector);

}  // namespace oddsweep
