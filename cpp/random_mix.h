// The constants of random.h's mixer, apart from its functions: the SIMD kernels' eight-lane copy
// of it (bits24_lanes in the pack headers) uses them, and a kernel's translation unit, compiled
// for AVX2 or AVX-512, must not instantiate inline functions that the rest of the program could
// link to (random.h's).
#pragma once

#include <cstdint>

namespace shoal {

/// SplitMix64's finaliser's multipliers (Steele, Lea & Flood 2014).
constexpr std::uint64_t kMixMultiplier1 = 0xbf58476d1ce4e5b9ULL;
constexpr std::uint64_t kMixMultiplier2 = 0x94d049bb133111ebULL;
/// An odd constant that spreads a counter over the word before it is mixed with a stream's key.
constexpr std::uint64_t kCounterSpread = 0x8cb92ba72f3d8dd7ULL;

}  // namespace shoal
