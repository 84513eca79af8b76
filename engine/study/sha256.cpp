// SHA-256 (FIPS 180-4, section 6.2), for the `study_sha256` attribute of a results file: the
// fingerprint that ties a results file to the exact study text that produced it.
//
// The message is padded to a multiple of 512 bits (a 1 bit, zeros, then the 64-bit big-endian
// bit length) and processed block by block. For each 512-bit block the schedule is
//
//     W_t = M_t                                                  0 <= t < 16
//     W_t = s1(W_{t-2}) + W_{t-7} + s0(W_{t-15}) + W_{t-16}      16 <= t < 64
//     s0(x) = ROTR7(x) ^ ROTR18(x) ^ SHR3(x),  s1(x) = ROTR17(x) ^ ROTR19(x) ^ SHR10(x)
//
// and 64 rounds update the working variables a..h with
//
//     T1 = h + S1(e) + Ch(e, f, g) + K_t + W_t,   T2 = S0(a) + Maj(a, b, c)
//     S0(a) = ROTR2 ^ ROTR13 ^ ROTR22,   S1(e) = ROTR6 ^ ROTR11 ^ ROTR25
//
// All arithmetic is modulo 2^32 (std::uint32_t wraps by definition).
#include "study.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>

namespace oddsweep {

namespace {

// First 32 bits of the fractional parts of the cube roots of the first 64 primes.
constexpr std::array<std::uint32_t, 64> kRoundConstants = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

// First 32 bits of the fractional parts of the square roots of the first 8 primes.
constexpr std::array<std::uint32_t, 8> kInitialHash = {
    0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};

void compress(std::array<std::uint32_t, 8>& hash, const unsigned char* block) {
  std::array<std::uint32_t, 64> w{};
  for (int t = 0; t < 16; ++t) {
    w[t] = std::uint32_t{block[4 * t]} << 24 | std::uint32_t{block[4 * t + 1]} << 16 |
           std::uint32_t{block[4 * t + 2]} << 8 | std::uint32_t{block[4 * t + 3]};
  }
  for (int t = 16; t < 64; ++t) {
    const std::uint32_t s0 = std::rotr(w[t - 15], 7) ^ std::rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
    const std::uint32_t s1 = std::rotr(w[t - 2], 17) ^ std::rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
    w[t] = s1 + w[t - 7] + s0 + w[t - 16];
  }
  auto [a, b, c, d, e, f, g, h] = hash;
  for (int t = 0; t < 64; ++t) {
    const std::uint32_t big_s1 = std::rotr(e, 6) ^ std::rotr(e, 11) ^ std::rotr(e, 25);
    const std::uint32_t choose = (e & f) ^ (~e & g);
    const std::uint32_t t1 = h + big_s1 + choose + kRoundConstants[t] + w[t];
    const std::uint32_t big_s0 = std::rotr(a, 2) ^ std::rotr(a, 13) ^ std::rotr(a, 22);
    const std::uint32_t majority = (a & b) ^ (a & c) ^ (b & c);
    const std::uint32_t t2 = big_s0 + majority;
    h = g;
    g = f;
    f = e;
    e = d + t1;
    d = c;
    c = b;
    b = a;
    a = t1 + t2;
  }
  const std::array<std::uint32_t, 8> working = {a, b, c, d, e, f, g, h};
  for (std::size_t i = 0; i < 8; ++i) hash[i] += working[i];
}

}  // namespace

Sha256::Sha256() : hash_(kInitialHash) {}

void Sha256::update(std::string_view bytes) {
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t n = bytes.size();
  length_ += n;
  if (filled_ > 0) {
    const std::size_t taken = std::min(n, block_.size() - filled_);
    std::copy(data, data + taken, block_.begin() + static_cast<std::ptrdiff_t>(filled_));
    filled_ += taken;
    data += taken;
    n -= taken;
    if (filled_ < block_.size()) return;
    compress(hash_, block_.data());
    filled_ = 0;
  }
  for (; n >= 64; data += 64, n -= 64) compress(hash_, data);
  std::copy(data, data + n, block_.begin());
  filled_ = n;
}

std::string Sha256::hex() {
  // Padding: the tail of the message, 0x80, zeros, and the length in bits (big-endian), in one
  // block, or two when fewer than 9 bytes are left after the tail.
  std::array<unsigned char, 128> tail{};
  std::copy(block_.begin(), block_.begin() + static_cast<std::ptrdiff_t>(filled_), tail.begin());
  tail[filled_] = 0x80;
  const std::size_t tail_size = filled_ + 9 <= 64 ? 64 : 128;
  const std::uint64_t bit_length = length_ * 8;
  for (std::size_t i = 0; i < 8; ++i) {
    tail[tail_size - 1 - i] = static_cast<unsigned char>(bit_length >> (8 * i));
  }
  std::array<std::uint32_t, 8> hash = hash_;
  for (std::size_t offset = 0; offset < tail_size; offset += 64) compress(hash, &tail[offset]);

  static constexpr char kHexDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(64);
  for (const std::uint32_t word : hash) {
    for (int shift = 28; shift >= 0; shift -= 4) hex += kHexDigits[(word >> shift) & 0xf];
  }
  return hex;
}

std::string sha256_hex(const std::string& bytes) {
  Sha256 hash;
  hash.update(bytes);
  return hash.hex();
}

}  // namespace oddsweep
