#include "eigen_decomposition.hpp"

#include <Eigen/Eigenvalues>

namespace oddsweep {

EigenDecomposition eigen_decomposition(const Eigen::MatrixXd& a, bool with_vectors) {
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(a, with_vectors);
  EigenDecomposition out;
  out.converged = solver.info() == Eigen::Success;
  if (!out.converged) return out;
  out.values = solver.eigenvalues();
  if (with_vectors) out.vectors = solver.eigenvectors();
  return out;
}

}  // namespace oddsweep
