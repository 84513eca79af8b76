// The failures-by-kind report of `oddsweep run` (after the rows are written) and `oddsweep info`.
#include "store.hpp"

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace oddsweep {

namespace {

/// A message with each run of digits (and the points inside it) as '#': messages that differ
/// only in their numbers (the time a solver stopped at) are one kind.
std::string failure_kind(const std::string& message) {
  std::string key;
  for (std::size_t i = 0; i < message.size(); ++i) {
    const bool digit = std::isdigit(static_cast<unsigned char>(message[i])) != 0;
    if (!digit) {
      key += message[i];
    } else if (key.empty() || key.back() != '#') {
      key += '#';
    }
    while (digit && i + 1 < message.size() &&
           (std::isdigit(static_cast<unsigned char>(message[i + 1])) || message[i + 1] == '.')) {
      ++i;
    }
  }
  return key;
}

}  // namespace

std::string failure_report(const std::unordered_map<std::uint64_t, std::string>& failed) {
  if (failed.empty()) return "";
  struct Seen {
    std::uint64_t count = 0;
    std::uint64_t first = 0;
    std::string message;  ///< the first job's
  };
  std::map<std::string, Seen> by_kind;
  for (const auto& [job, text] : failed) {
    const std::string message(text.c_str());  // to its first NUL, as the file keeps it
    Seen& seen = by_kind[failure_kind(message)];
    if (seen.count == 0 || job < seen.first) {
      seen.first = job;
      seen.message = message;
    }
    ++seen.count;
  }
  std::vector<std::pair<std::string, Seen>> ordered(by_kind.begin(), by_kind.end());
  std::sort(ordered.begin(), ordered.end(),
            [](const auto& a, const auto& b) { return a.second.first < b.second.first; });
  constexpr std::size_t kShown = 10;
  constexpr std::size_t kMessageLength = 300;
  std::string report = std::to_string(failed.size()) + " failed job(s), " +
                       std::to_string(ordered.size()) + " kind(s) of failure:\n";
  for (std::size_t k = 0; k < ordered.size() && k < kShown; ++k) {
    std::string message = ordered[k].second.message;
    if (message.size() > kMessageLength) message = message.substr(0, kMessageLength) + "...";
    report += "  " + std::to_string(ordered[k].second.count) + " x (first: job " +
              std::to_string(ordered[k].second.first) + "): " + message + "\n";
  }
  if (ordered.size() > kShown) {
    report += "  ... and " + std::to_string(ordered.size() - kShown) +
              " more (the file's /message has every job's)\n";
  }
  return report;
}

}  // namespace oddsweep
