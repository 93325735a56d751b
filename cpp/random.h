// Counter-based random numbers: a value is a pure function of (seed, stream, counter).
//
// No generator state is carried between fish or threads, so a school gives bit-for-bit the same
// numbers whatever order or thread its fish are processed in. The mixer is SplitMix64's
// finaliser (Steele, Lea & Flood 2014), applied to a combination of the three words.
#pragma once

#include <cmath>
#include <cstdint>

#include "random_mix.h"

namespace shoal {

inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * kMixMultiplier1;
  z = (z ^ (z >> 27)) * kMixMultiplier2;
  return z ^ (z >> 31);
}

/// The part of the mix that depends on (seed, stream) alone.
inline std::uint64_t stream_key(std::uint64_t seed, std::uint64_t stream) {
  return mix64(mix64(seed + 0x9e3779b97f4a7c15ULL) ^ (stream * 0xd1b54a32d192ed03ULL));
}

/// 64 random bits for (seed, stream, counter).
inline std::uint64_t random_bits(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  return mix64(stream_key(seed, stream) ^ (counter * kCounterSpread));
}

/// 53 random bits from a stream's key as a double in [0, 1).
inline double uniform_from_key(std::uint64_t key, std::uint64_t counter) {
  return static_cast<double>(mix64(key ^ (counter * kCounterSpread)) >> 11) * 0x1.0p-53;
}

/// Uniform in [0, 1), 53 bits.
inline double random_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  return uniform_from_key(stream_key(seed, stream), counter);
}

/// One standard normal by Box-Muller from two consecutive counters (counter and counter + 1):
/// r cos(2 pi u2), r = sqrt(-2 ln u1), in double (for the spawn, not the step; the step's random
/// turn draws its own in float, eight fish at a time: motion_kernel_impl.h, wander_uniforms).
inline double random_normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  const std::uint64_t key = stream_key(seed, stream);
  const double u1 = 1.0 - uniform_from_key(key, counter);  // (0, 1]: log is finite
  const double u2 = uniform_from_key(key, counter + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace shoal
