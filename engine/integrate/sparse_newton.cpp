// The sparse Newton matrix's pattern and values (sparse_newton.hpp).
#include "sparse_newton.hpp"

#include <algorithm>

namespace oddsweep {

SolverPattern with_diagonal(const SparsityPattern& model) {
  SolverPattern s;
  SparsityPattern& p = s.pattern;
  p.size = model.size;
  p.col_start.assign(model.size + 1, 0);
  bool complete = true;
  for (std::size_t c = 0; c < model.size; ++c) {
    const auto begin = model.row_index.begin() + model.col_start[c];
    const auto end = model.row_index.begin() + model.col_start[c + 1];
    const auto diagonal = std::lower_bound(begin, end, static_cast<std::int64_t>(c));
    const bool present = diagonal != end && *diagonal == static_cast<std::int64_t>(c);
    complete = complete && present;
    for (auto it = begin; it != end; ++it) {
      if (it == diagonal && !present) p.row_index.push_back(static_cast<std::int64_t>(c));
      s.slot.push_back(static_cast<std::int64_t>(p.row_index.size()));
      p.row_index.push_back(*it);
    }
    if (diagonal == end && !present) p.row_index.push_back(static_cast<std::int64_t>(c));
    p.col_start[c + 1] = static_cast<std::int64_t>(p.row_index.size());
  }
  if (complete) s.slot.clear();
  for (std::size_t c = 0; c < p.size; ++c) {
    const auto begin = p.row_index.begin() + p.col_start[c];
    const auto end = p.row_index.begin() + p.col_start[c + 1];
    s.diagonal.push_back(std::lower_bound(begin, end, static_cast<std::int64_t>(c)) -
                         p.row_index.begin());
  }
  return s;
}

void SolverPattern::newton_matrix(std::span<const double> jacobian, double gamma, double* m) const {
  if (slot.empty()) {
    for (std::size_t k = 0; k < jacobian.size(); ++k) m[k] = -gamma * jacobian[k];
  } else {
    std::fill(m, m + pattern.nonzeros(), 0.0);
    for (std::size_t k = 0; k < jacobian.size(); ++k) m[slot[k]] = -gamma * jacobian[k];
  }
  for (const std::int64_t d : diagonal) m[d] += 1.0;
}

}  // namespace oddsweep
