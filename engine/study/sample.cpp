// Sampled designs (sample.hpp says which constructions and why).
//
// Sobol' points. Coordinate k uses the primitive polynomial of degree s with inner
// coefficients a (Joe & Kuo's table, dimension k + 1) and initial direction numbers m_1..m_s;
// for i > s,
//
//     m_i = 2 a_1 m_{i-1} ^ 4 a_2 m_{i-2} ^ ... ^ 2^{s-1} a_{s-1} m_{i-s+1} ^ 2^s m_{i-s} ^ m_{i-s}
//
// and V_i = m_i 2^{32-i}. Point n is the XOR of the V_{j+1} over the set bits j of its Gray
// code n ^ (n >> 1), which is the order of Antonov & Saleev and of Joe & Kuo's program (the
// first coordinate has every m_i = 1). Coordinate k of the scrambled point is
//
//     y = L_k x ^ e_k      (bits as vectors over GF(2), most significant first)
//
// with L_k lower triangular with a unit diagonal and e_k a shift, all bits below the diagonal
// and of e_k uniform (Matousek 1998, "random linear scrambling" with a digital shift): row i of
// L_k is the mask of the bits of x that output bit i sums. The value is (y + 1/2) 2^-32, the
// centre of its cell, inside (0, 1), so that no inverse distribution function meets 0 or 1.
//
// Each random quantity takes its own SplitMix64 stream, seeded from the study's seed and a tag
// (one per use), so that changing one construction never moves another's numbers.
#include "sample.hpp"

#include "error.hpp"

#include <boost/math/distributions/normal.hpp>

#include <array>
#include <bit>
#include <cmath>
#include <numeric>

namespace oddsweep {

namespace {

/// Joe & Kuo (2008), new-joe-kuo-6.21201: dimensions 2 to 32 as (s, a, m_1..m_s).
struct Primitive {
  unsigned s, a;
  std::array<std::uint32_t, 7> m;
};
constexpr std::array<Primitive, kMaxSampleDimension - 1> kJoeKuo = {{
    {1, 0, {1}},
    {2, 1, {1, 3}},
    {3, 1, {1, 3, 1}},
    {3, 2, {1, 1, 1}},
    {4, 1, {1, 1, 3, 3}},
    {4, 4, {1, 3, 5, 13}},
    {5, 2, {1, 1, 5, 5, 17}},
    {5, 4, {1, 1, 5, 5, 5}},
    {5, 7, {1, 1, 7, 11, 19}},
    {5, 11, {1, 1, 5, 1, 1}},
    {5, 13, {1, 1, 1, 3, 11}},
    {5, 14, {1, 3, 5, 5, 31}},
    {6, 1, {1, 3, 3, 9, 7, 49}},
    {6, 13, {1, 1, 1, 15, 21, 21}},
    {6, 16, {1, 3, 1, 13, 27, 49}},
    {6, 19, {1, 1, 1, 15, 7, 5}},
    {6, 22, {1, 3, 1, 15, 13, 25}},
    {6, 25, {1, 1, 5, 5, 19, 61}},
    {7, 1, {1, 3, 7, 11, 23, 15, 103}},
    {7, 4, {1, 3, 7, 13, 13, 15, 69}},
    {7, 7, {1, 1, 3, 13, 7, 35, 63}},
    {7, 8, {1, 3, 5, 9, 1, 25, 53}},
    {7, 14, {1, 3, 1, 13, 9, 35, 107}},
    {7, 19, {1, 3, 1, 5, 27, 61, 31}},
    {7, 21, {1, 1, 5, 11, 19, 41, 61}},
    {7, 28, {1, 3, 5, 3, 3, 13, 69}},
    {7, 31, {1, 1, 7, 13, 1, 19, 1}},
    {7, 32, {1, 3, 7, 5, 13, 19, 59}},
    {7, 37, {1, 1, 3, 9, 25, 29, 41}},
    {7, 41, {1, 3, 5, 13, 23, 1, 55}},
    {7, 42, {1, 3, 7, 3, 13, 59, 17}},
}};

constexpr int kBits = 32;
using Directions = std::array<std::uint32_t, kBits>;  ///< V_1..V_32

std::array<Directions, kMaxSampleDimension> make_directions() {
  std::array<Directions, kMaxSampleDimension> all{};
  for (int i = 0; i < kBits; ++i) all[0][i] = std::uint32_t{1} << (kBits - 1 - i);
  for (std::size_t k = 1; k < kMaxSampleDimension; ++k) {
    const Primitive& p = kJoeKuo[k - 1];
    Directions& v = all[k];
    for (unsigned i = 0; i < p.s; ++i) v[i] = p.m[i] << (kBits - 1 - i);
    for (unsigned i = p.s; i < kBits; ++i) {
      v[i] = v[i - p.s] ^ (v[i - p.s] >> p.s);
      for (unsigned j = 1; j < p.s; ++j) {
        if ((p.a >> (p.s - 1 - j)) & 1U) v[i] ^= v[i - j];
      }
    }
  }
  return all;
}

const std::array<Directions, kMaxSampleDimension>& directions() {
  static const auto table = make_directions();
  return table;
}

constexpr std::array<unsigned, kMaxSampleDimension> kPrimes = {
    2,  3,  5,  7,  11, 13, 17, 19, 23, 29,  31,  37,  41,  43,  47,  53,
    59, 61, 67, 71, 73, 79, 83, 89, 97, 101, 103, 107, 109, 113, 127, 131};

/// Stream tags: one SplitMix64 stream per use of randomness.
constexpr std::uint64_t kRandomTag = 0x72616e646f6d0000;  // "random"
constexpr std::uint64_t kLhsPermutationTag = 0x6c68737000000000;
constexpr std::uint64_t kLhsOffsetTag = 0x6c68736f00000000;
constexpr std::uint64_t kSobolScrambleTag = 0x736f626f6c000000;

std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t tag, std::uint64_t k) {
  return splitmix64(seed ^ tag, k);
}

void check_dimension(std::size_t dimension) {
  if (dimension == 0 || dimension > kMaxSampleDimension) {
    throw Error("sample: a design of " + std::to_string(dimension) + " coordinates (1 to " +
                std::to_string(kMaxSampleDimension) + ")");
  }
}

double standard_normal_quantile(double u) {
  static const boost::math::normal_distribution<double> standard;
  return boost::math::quantile(standard, u);
}

double standard_normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

}  // namespace

std::uint64_t splitmix64(std::uint64_t seed, std::uint64_t k) {
  std::uint64_t z = seed + (k + 1) * 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t uniform_below(std::uint64_t bits, std::uint64_t n) {
  __extension__ using Wide = unsigned __int128;
  return static_cast<std::uint64_t>((static_cast<Wide>(bits) * n) >> 64);
}

double unit_interval(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 0.5) * 0x1p-53;
}

std::uint32_t sobol_integer(std::uint64_t n, std::size_t k) {
  check_dimension(k + 1);
  const Directions& v = directions()[k];
  std::uint64_t gray = n ^ (n >> 1);
  std::uint32_t x = 0;
  for (int j = 0; gray != 0 && j < kBits; ++j, gray >>= 1) {
    if (gray & 1U) x ^= v[j];
  }
  return x;
}

double radical_inverse(std::uint64_t n, unsigned base) {
  double value = 0;
  double scale = 1.0 / base;
  for (; n > 0; n /= base, scale /= base) value += static_cast<double>(n % base) * scale;
  return value;
}

unsigned prime(std::size_t k) {
  check_dimension(k + 1);
  return kPrimes[k];
}

std::vector<double> unit_design(SampleMethod method, std::uint64_t points, std::size_t dimension,
                                std::uint64_t seed) {
  check_dimension(dimension);
  std::vector<double> u(points * dimension);
  switch (method) {
    case SampleMethod::random:
      for (std::uint64_t n = 0; n < points; ++n) {
        for (std::size_t k = 0; k < dimension; ++k) {
          u[n * dimension + k] = unit_interval(splitmix64(seed ^ kRandomTag, n * dimension + k));
        }
      }
      break;
    case SampleMethod::lhs:
      for (std::size_t k = 0; k < dimension; ++k) {
        std::vector<std::uint64_t> order(points);
        std::iota(order.begin(), order.end(), std::uint64_t{0});
        const std::uint64_t permutation_seed = stream_seed(seed, kLhsPermutationTag, k);
        for (std::uint64_t i = points; i > 1; --i) {  // Fisher-Yates: j uniform in [0, i)
          const std::uint64_t j = uniform_below(splitmix64(permutation_seed, i), i);
          std::swap(order[i - 1], order[j]);
        }
        const std::uint64_t offset_seed = stream_seed(seed, kLhsOffsetTag, k);
        for (std::uint64_t n = 0; n < points; ++n) {
          const double v = unit_interval(splitmix64(offset_seed, n));
          u[n * dimension + k] = (static_cast<double>(order[n]) + v) / static_cast<double>(points);
        }
      }
      break;
    case SampleMethod::sobol:
      for (std::size_t k = 0; k < dimension; ++k) {
        std::array<std::uint32_t, kBits> rows{};  // row i: the bits of x that output bit i sums
        for (int i = 0; i < kBits; ++i) {
          const std::uint32_t diagonal = std::uint32_t{1} << (kBits - 1 - i);
          const std::uint32_t above = ~((diagonal << 1) - 1);  // more significant than diagonal
          const auto bits = static_cast<std::uint32_t>(
              splitmix64(stream_seed(seed, kSobolScrambleTag, k), static_cast<std::uint64_t>(i)) >>
              32);
          rows[i] = diagonal | (i == 0 ? 0 : bits & above);
        }
        const auto shift = static_cast<std::uint32_t>(
            splitmix64(stream_seed(seed, kSobolScrambleTag, k), kBits) >> 32);
        for (std::uint64_t n = 0; n < points; ++n) {
          const std::uint32_t x = sobol_integer(n, k);
          std::uint32_t y = 0;
          for (int i = 0; i < kBits; ++i) {
            const auto bit = static_cast<std::uint32_t>(std::popcount(x & rows[i]) & 1);
            y |= bit << (kBits - 1 - i);
          }
          y ^= shift;
          u[n * dimension + k] = (static_cast<double>(y) + 0.5) * 0x1p-32;
        }
      }
      break;
    case SampleMethod::halton:
      for (std::uint64_t n = 0; n < points; ++n) {
        for (std::size_t k = 0; k < dimension; ++k) {
          u[n * dimension + k] = radical_inverse(n + 1, kPrimes[k]);
        }
      }
      break;
  }
  return u;
}

double inverse_cdf(const Distribution& d, double u) {
  const auto& p = d.parameters;
  switch (d.kind) {
    case DistributionKind::uniform:
      return std::min(p[1], p[0] + (p[1] - p[0]) * u);
    case DistributionKind::normal:
      return p[0] + p[1] * standard_normal_quantile(u);
    case DistributionKind::truncated_normal: {
      const double alpha = (p[2] - p[0]) / p[1];
      const double beta = (p[3] - p[0]) / p[1];
      // In the upper tail, the mirrored law keeps the probabilities away from 1, where
      // their differences lose their digits.
      const double z =
          alpha > 0 ? -standard_normal_quantile(
                          standard_normal_cdf(-beta) +
                          (1 - u) * (standard_normal_cdf(-alpha) - standard_normal_cdf(-beta)))
                    : standard_normal_quantile(
                          standard_normal_cdf(alpha) +
                          u * (standard_normal_cdf(beta) - standard_normal_cdf(alpha)));
      return std::clamp(p[0] + p[1] * z, p[2], p[3]);
    }
    case DistributionKind::lognormal:
      return std::exp(p[0] + p[1] * standard_normal_quantile(u));
  }
  return 0;
}

Support support(const Distribution& d) {
  const double inf = std::numeric_limits<double>::infinity();
  const auto& p = d.parameters;
  switch (d.kind) {
    case DistributionKind::uniform:
      return {p[0], p[1], false, false};
    case DistributionKind::normal:
      return {-inf, inf, true, true};
    case DistributionKind::truncated_normal:
      return {p[2], p[3], false, false};
    case DistributionKind::lognormal:
      return {0, inf, true, true};
  }
  return {-inf, inf, true, true};
}

const char* distribution_name(DistributionKind kind) {
  switch (kind) {
    case DistributionKind::uniform:
      return "uniform";
    case DistributionKind::normal:
      return "normal";
    case DistributionKind::truncated_normal:
      return "truncated_normal";
    case DistributionKind::lognormal:
      return "lognormal";
  }
  return "";
}

const char* sample_method_name(SampleMethod method) {
  switch (method) {
    case SampleMethod::random:
      return "random";
    case SampleMethod::lhs:
      return "lhs";
    case SampleMethod::sobol:
      return "sobol";
    case SampleMethod::halton:
      return "halton";
  }
  return "";
}

std::pair<double, double> distribution_moments(const Distribution& d) {
  const auto& p = d.parameters;
  switch (d.kind) {
    case DistributionKind::uniform:
      return {(p[0] + p[1]) / 2, (p[1] - p[0]) * (p[1] - p[0]) / 12};
    case DistributionKind::normal:
      return {p[0], p[1] * p[1]};
    case DistributionKind::truncated_normal: {
      // Johnson, Kotz & Balakrishnan (1994), eqs. 13.134-13.135.
      const double alpha = (p[2] - p[0]) / p[1];
      const double beta = (p[3] - p[0]) / p[1];
      const auto phi = [](double z) { return std::exp(-z * z / 2) / std::sqrt(2 * M_PI); };
      const double mass = standard_normal_cdf(beta) - standard_normal_cdf(alpha);
      const double ratio = (phi(alpha) - phi(beta)) / mass;
      const double spread = (alpha * phi(alpha) - beta * phi(beta)) / mass;
      return {p[0] + p[1] * ratio, p[1] * p[1] * (1 + spread - ratio * ratio)};
    }
    case DistributionKind::lognormal: {
      const double s2 = p[1] * p[1];
      return {std::exp(p[0] + s2 / 2), std::expm1(s2) * std::exp(2 * p[0] + s2)};
    }
  }
  return {0, 0};
}

std::uint64_t sample_points(const SampleSpec& spec) {
  const std::uint64_t blocks =
      spec.design == SampleDesignKind::saltelli ? spec.inputs.size() + 2 : 1;
  return spec.size * blocks;
}

SampleDesign::SampleDesign(const SampleSpec& spec)
    : inputs_(spec.inputs.size()), points_(sample_points(spec)), kind_(spec.design) {
  const std::size_t d = inputs_;
  const bool saltelli = kind_ == SampleDesignKind::saltelli;
  const std::size_t dimension = saltelli ? 2 * d : d;
  const std::vector<double> u = unit_design(spec.method, spec.size, dimension, spec.seed);
  values_.resize(points_ * d);
  for (std::uint64_t n = 0; n < spec.size; ++n) {
    const double* a = u.data() + n * dimension;
    const double* b = saltelli ? a + d : a;
    const std::size_t blocks = saltelli ? d + 2 : 1;
    for (std::size_t block = 0; block < blocks; ++block) {
      double* out = values_.data() + (n * blocks + block) * d;
      for (std::size_t i = 0; i < d; ++i) {
        const bool from_b = block == 1 || (block >= 2 && i == block - 2);
        out[i] = inverse_cdf(spec.inputs[i].distribution, from_b ? b[i] : a[i]);
      }
    }
  }
}

std::vector<double> SampleDesign::input_values(std::size_t input) const {
  std::vector<double> values(points_);
  for (std::uint64_t s = 0; s < points_; ++s) values[s] = values_[s * inputs_ + input];
  return values;
}

int SampleDesign::block(std::uint64_t s) const {
  return kind_ == SampleDesignKind::saltelli ? static_cast<int>(s % (inputs_ + 2)) : 0;
}

std::uint64_t SampleDesign::base(std::uint64_t s) const {
  return kind_ == SampleDesignKind::saltelli ? s / (inputs_ + 2) : s;
}

}  // namespace oddsweep
