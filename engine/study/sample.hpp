// Sampled designs: the draws of a study's uncertain inputs (`sample:`, configs/README.md).
//
// A design is a matrix of points u in (0, 1)^D from one of four published constructions,
// mapped input by input through the inverse distribution function of its law:
//
//   random   SplitMix64 (Steele, Lea & Flood 2014): u_{n,k} = output n D + k of the generator
//            seeded with the study's seed, a counter-based stream (a point never depends on
//            how many there are);
//   lhs      Latin hypercube (McKay, Beckman & Conover 1979): u_{n,k} = (pi_k(n) + v_{n,k})/N
//            with pi_k a uniform random permutation (Fisher-Yates) and v uniform in [0, 1);
//   sobol    Sobol' (1967) points in Gray-code order (Antonov & Saleev 1979) with the
//            direction numbers of Joe & Kuo (2008, new-joe-kuo-6.21201), scrambled by a random
//            linear matrix scramble and a digital shift (Matousek 1998; Owen 2003), which keeps
//            every (t, m, s)-net property of the points;
//   halton   Halton (1960): the radical inverse of n + 1 in the k-th prime (no randomisation:
//            the seed does not change these points).
//
// Every point of random, sobol and halton is a function of its index alone, so a design of
// 2N points begins with the design of N: a grown study recomputes none of the first N jobs
// (--reuse takes their rows over). A Latin hypercube of N points is not part of one of 2N.
//
// A Saltelli design (Saltelli 2002; Saltelli et al. 2010) of N base points over d inputs
// draws D = 2d coordinates per base point n: A_n (the first d) and B_n (the last d); its
// sample points are, in this order for every n, A_n, B_n and AB^i_n (A_n with coordinate i
// from B_n), i = 1..d: point s = n (d + 2) + block, block 0 = A, 1 = B, 2 + i - 1 = AB^i.
// A plain design of N draws uses D = d coordinates.
#pragma once

#include "study.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

/// Points along a study's `sample` dimension. The design is held in memory (8 bytes a
/// coordinate) and every point is a job of each grid point.
constexpr std::uint64_t kMaxSamplePoints = std::uint64_t{1} << 24;
/// Coordinates of one design point that the Sobol' and Halton constructions provide (the
/// Joe-Kuo table's first 32 dimensions; a Saltelli design uses two per input).
constexpr std::size_t kMaxSampleDimension = 32;

/// Output k (0, 1, ...) of SplitMix64 seeded with `seed`: the finaliser of Steele et al. 2014
/// applied to seed + (k + 1) * 0x9e3779b97f4a7c15.
std::uint64_t splitmix64(std::uint64_t seed, std::uint64_t k);
/// The 53 high bits of `bits` as a double in (0, 1): (bits >> 11 + 1/2) 2^-53.
double unit_interval(std::uint64_t bits);
/// An index uniform in [0, n) from 64 uniform bits: the high word of bits n (Lemire 2019).
std::uint64_t uniform_below(std::uint64_t bits, std::uint64_t n);
/// Coordinate k (0-based, k < kMaxSampleDimension) of the unscrambled Sobol' point n, as the
/// 32-bit integer whose value over 2^32 the point is.
std::uint32_t sobol_integer(std::uint64_t n, std::size_t k);
/// The radical inverse of n in `base`: the digits of n mirrored about the radix point.
double radical_inverse(std::uint64_t n, unsigned base);
/// The k-th prime (k = 0: 2), k < kMaxSampleDimension.
unsigned prime(std::size_t k);

/// `points` x `dimension` coordinates in (0, 1), row-major, of `method` with `seed`.
std::vector<double> unit_design(SampleMethod method, std::uint64_t points, std::size_t dimension,
                                std::uint64_t seed);

/// The value of `distribution` at probability u in (0, 1) (its inverse distribution function;
/// Boost.Math's normal quantile, from erfc_inv).
double inverse_cdf(const Distribution& distribution, double u);
/// The smallest closed interval that holds every value of `distribution` (infinite ends for
/// the normal, (0, inf) for the lognormal), and whether each end is itself excluded.
struct Support {
  double lower, upper;
  bool lower_open, upper_open;
};
Support support(const Distribution& distribution);
/// The law's name as a study writes it: uniform, normal, truncated_normal, lognormal.
const char* distribution_name(DistributionKind kind);
const char* sample_method_name(SampleMethod method);
/// The mean and variance of `distribution` (closed forms), for the known-answer tests and the
/// file's description of each input.
std::pair<double, double> distribution_moments(const Distribution& distribution);

/// Points along `sample` of a study's design: size (plain) or size (d + 2) (saltelli).
std::uint64_t sample_points(const SampleSpec& spec);

/// The drawn inputs of every sample point.
class SampleDesign {
 public:
  explicit SampleDesign(const SampleSpec& spec);
  /// Points along `sample`.
  std::uint64_t size() const { return points_; }
  /// Inputs per point (the spec's, file order).
  std::size_t inputs() const { return inputs_; }
  /// The inputs' values at sample point s.
  std::span<const double> point(std::uint64_t s) const {
    return {values_.data() + s * inputs_, inputs_};
  }
  /// One input's values over every sample point.
  std::vector<double> input_values(std::size_t input) const;
  /// Saltelli designs: the block (0 = A, 1 = B, 2 + i = AB^{i+1}) and base point of sample
  /// point s; plain designs: block 0 and base s.
  int block(std::uint64_t s) const;
  std::uint64_t base(std::uint64_t s) const;
  SampleDesignKind kind() const { return kind_; }

 private:
  std::size_t inputs_;
  std::uint64_t points_;
  SampleDesignKind kind_;
  std::vector<double> values_;
};

}  // namespace oddsweep
