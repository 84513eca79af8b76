#include "suggest.hpp"

#include <algorithm>
#include <limits>

namespace oddsweep {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  // d[i][j]: the distance between the first i characters of a and the first j of b, three
  // rows kept (a swap looks two rows back).
  const std::size_t n = b.size();
  std::vector<std::size_t> before(n + 1), previous(n + 1), current(n + 1);
  for (std::size_t j = 0; j <= n; ++j) previous[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (std::size_t j = 1; j <= n; ++j) {
      const std::size_t substitution = a[i - 1] == b[j - 1] ? 0 : 1;
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + substitution});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        current[j] = std::min(current[j], before[j - 2] + 1);
      }
    }
    before.swap(previous);
    previous.swap(current);
  }
  return previous[n];
}

std::vector<std::string> nearest_names(const std::string& name,
                                       const std::vector<std::string>& valid) {
  if (std::find(valid.begin(), valid.end(), name) != valid.end()) return {};
  std::size_t best = std::numeric_limits<std::size_t>::max();
  std::vector<std::string> nearest;
  for (const auto& candidate : valid) {
    const std::size_t length = std::max(name.size(), candidate.size());
    const std::size_t limit = std::max<std::size_t>(1, std::min<std::size_t>(3, length / 3));
    const std::size_t distance = edit_distance(name, candidate);
    if (distance > limit || distance > best) continue;
    if (distance < best) nearest.clear();
    best = distance;
    if (std::find(nearest.begin(), nearest.end(), candidate) == nearest.end()) {
      nearest.push_back(candidate);
    }
  }
  return nearest;
}

std::string did_you_mean(const std::string& name, const std::vector<std::string>& valid) {
  const std::vector<std::string> nearest = nearest_names(name, valid);
  if (nearest.empty()) return {};
  std::string text = "did you mean ";
  for (std::size_t k = 0; k < nearest.size(); ++k) {
    text += (k == 0 ? "" : k + 1 == nearest.size() ? " or " : ", ") + ("'" + nearest[k] + "'");
  }
  return text + "? ";
}

}  // namespace oddsweep
