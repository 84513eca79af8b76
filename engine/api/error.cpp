#include "error.hpp"

#include <charconv>

namespace oddsweep {

std::string format_number(double value) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, value).ptr;
  return std::string(buffer, end);
}

}  // namespace oddsweep
