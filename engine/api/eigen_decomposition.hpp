// Eigenvalues and eigenvectors of a real square matrix, compiled in one place.
//
// Eigen's EigenSolver (Hessenberg reduction, real Schur form, back substitution) is a header
// template that adds about 6 s of compile time to every translation unit instantiating it;
// the threshold search, the Hopf analysis and three models each did. Behind this function it
// is instantiated once (eigen_decomposition.cpp), with the same results bit for bit.
#pragma once

#include <Eigen/Core>

namespace oddsweep {

struct EigenDecomposition {
  bool converged = false;    ///< Eigen's QR iteration converged; nothing below is valid if not
  Eigen::VectorXcd values;   ///< Eigen's order; a conjugate pair is two adjacent entries
  Eigen::MatrixXcd vectors;  ///< column k belongs to values(k), unit length; empty unless asked
};

/// The eigen-decomposition of `a` (square), with the eigenvectors when `with_vectors`.
EigenDecomposition eigen_decomposition(const Eigen::MatrixXd& a, bool with_vectors);

}  // namespace oddsweep
