// The sparse Newton matrix of the implicit integrators: M = I - gamma J, which BDF (the sweep's
// CVODE, the orbits' CVODES) and ARKStep's DIRK factor with KLU, formed by the integrator
// itself in a pattern fixed per run (the model's with every diagonal entry added) instead of by
// SUNDIALS' own linear system function, which zeroes the whole matrix (values, row indices and
// column starts), has the Jacobian written, copies it into a saved matrix (or back from it),
// then scales and adds I: five passes over the entries where newton_matrix makes one (the
// hexagon: 7% of a sweep's time; the same values to the bit).
#pragma once

#include "model.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace oddsweep {

/// From this size on, a model with a sparse Jacobian gets KLU: SUNDIALS' dense LU is unblocked
/// and factors all n^2 entries where the lattices have ~10 per column (the ring of 12 and the
/// hexagon run faster with KLU; below 16 unknowns no study has been measured, so dense stays;
/// the timings: bench/README.md#measurements-behind-engine-constants).
inline constexpr std::size_t kSparseFromSize = 16;

/// KLU's fill-reducing ordering: 0 = AMD on the pattern of M + M^T (KLU's own default).
/// SUNDIALS' default is COLAMD (1), which orders for the pattern of M^T M: for M = I - gamma J
/// of a lattice, J = [[0, I], [A, B]] with A and B coupling neighbouring vertices both ways,
/// M^T M couples neighbours of neighbours, and COLAMD's factors come out larger: on the
/// lattices AMD's factors are smaller and need about 3 times fewer flops, which outweighs its
/// costlier analysis (once per job; the table is in
/// bench/README.md#measurements-behind-engine-constants). The ordering changes the factors and
/// so the results by rounding only.
inline constexpr int kKluOrdering = 0;

/// The pattern KLU factors: the model's with every diagonal entry added. CVODE forms
/// M = I - gamma J in place (SUNMatScaleAddI_Sparse), and where J's pattern lacks a diagonal
/// entry SUNDIALS 6.4 inserts it by shifting the arrays, or, when the matrix has no room,
/// allocates a new one: at every linear setup, O(nnz) and more than KLU's refactorisation of
/// the hexagon (28 unknowns, whose 4 quadrature columns are empty).
/// `slot[k]` is where the model's entry k lies in `pattern`; empty when the model's pattern
/// has its diagonal already (then both are the same). `diagonal[c]`: the entry (c, c).
struct SolverPattern {
  SparsityPattern pattern;
  std::vector<std::int64_t> slot;
  std::vector<std::int64_t> diagonal;

  /// M = I - gamma J into `m` (the pattern's nonzeros), J the model's values in its own
  /// pattern.
  void newton_matrix(std::span<const double> jacobian, double gamma, double* m) const;
};

SolverPattern with_diagonal(const SparsityPattern& model);

}  // namespace oddsweep
