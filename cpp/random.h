// Counter-based random numbers: a value is a pure function of (seed, stream, counter).
//
// No generator state is carried between fish or threads, so a school gives bit-for-bit the same
// numbers whatever order or thread its fish are processed in. The mixer is SplitMix64's
// finaliser (Steele, Lea & Flood 2014), applied to a combination of the three words.
#pragma once

#include <cmath>
#include <cstdint>

namespace shoal {

inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// 64 random bits for (seed, stream, counter).
inline std::uint64_t random_bits(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  std::uint64_t z = mix64(seed + 0x9e3779b97f4a7c15ULL);
  z = mix64(z ^ (stream * 0xd1b54a32d192ed03ULL));
  return mix64(z ^ (counter * 0x8cb92ba72f3d8dd7ULL));
}

/// Uniform in [0, 1), 53 bits.
inline double random_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  return static_cast<double>(random_bits(seed, stream, counter) >> 11) * 0x1.0p-53;
}

/// Standard normal by Box-Muller from two consecutive counters (counter and counter + 1).
inline double random_normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  const double u1 = 1.0 - random_uniform(seed, stream, counter);  // (0, 1]: log is finite
  const double u2 = random_uniform(seed, stream, counter + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace shoal
