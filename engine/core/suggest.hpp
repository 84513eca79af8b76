// "Did you mean": the valid names nearest to a misspelt one, by edit distance.
//
// The distance is the optimal string alignment distance (Damerau-Levenshtein without
// repeated edits of a substring): the fewest insertions, deletions, substitutions and swaps
// of two adjacent characters that turn one name into the other, each costing 1 (a change of
// case is a substitution). A name is suggested when it is within
//     max(1, min(3, length / 3))
// edits of the misspelt one (length: the longer of the two), so that `kapa` finds `kappa`
// and `xi` does not find `Q`; every name at the smallest such distance is suggested, in the
// order of the list given.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace oddsweep {

/// The optimal string alignment distance between `a` and `b` (file comment).
std::size_t edit_distance(const std::string& a, const std::string& b);

/// The names of `valid` nearest to `name` within the file comment's limit, in their order;
/// empty when none is near or when `name` is itself valid.
std::vector<std::string> nearest_names(const std::string& name,
                                       const std::vector<std::string>& valid);

/// "did you mean 'kappa'? " (or "did you mean 'a' or 'b'? "), ready to stand in front of the
/// list of valid names; empty when no name is near.
std::string did_you_mean(const std::string& name, const std::vector<std::string>& valid);

}  // namespace oddsweep
