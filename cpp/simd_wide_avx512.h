// What the kernels take from AVX-512 (F, VL, DQ, BW) beyond the eight-lane float packs, which
// are AVX2's (simd_pack_avx2.h) encoded by the compiler for AVX-512, with its 32 registers where
// AVX2 has 16: 64-bit integer lanes with a multiply, for the random turn's mixer eight lanes at
// once. Include after simd_pack_avx2.h, in a translation unit compiled for AVX-512
// (kernels_avx512.cpp).
//
// Why a path of its own when the CPU's 512-bit units may be two 256-bit halves (AMD Zen 4): the
// kernels' hot loops are bound by chains of latencies more than by the FP pipes (llvm-mca,
// znver3: stage B's loop 75 cycles a pack against a throughput bound of 43.5), and AVX2's 16
// registers spill in stage B. Measured in turns on one school, one thread (2026-12-21, three
// runs of 16 - 30 blocks a path), when this file also held stage C's closest points in double,
// eight lanes to a 512-bit register: the step took 0.91 - 0.93x the AVX2 path's time at 3,000
// fish and 0.92 - 0.945x at 10,000 (medians). Those closest points are now in float, in the
// eight-lane packs (neighbour_kernel_impl.h, 2026-12-25); what the path gains over AVX2 since
// has not been measured, the machines since having no AVX-512 (bench/README.md). Stage B in
// sixteen float lanes (its sums still added eight lanes at a time, in list order) was built too
// and was no faster (minimum 231 ns a fish-step against 212), so the float packs stay eight
// lanes wide.
#pragma once

#if !defined(__AVX512F__) || !defined(__AVX512VL__) || !defined(__AVX512DQ__) || !defined(__AVX512BW__)
#error "simd_wide_avx512.h needs -mavx512f -mavx512vl -mavx512dq -mavx512bw"
#endif

#include <immintrin.h>

#include <cstdint>

#include "random_mix.h"

namespace shoal {
namespace {

// Eight lanes of float(mix64(key[l] ^ salt) >> 40) (random.h's mixer, 24-bit integers, exact
// in float), in one 512-bit register of 64-bit lanes.
inline F8 bits24_lanes(const std::uint64_t* key, std::uint64_t salt) {
  const auto splat64 = [](std::uint64_t v) { return _mm512_set1_epi64(static_cast<long long>(v)); };
  __m512i z = _mm512_xor_si512(_mm512_loadu_si512(key), splat64(salt));
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 30)), splat64(kMixMultiplier1));
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 27)), splat64(kMixMultiplier2));
  z = _mm512_srli_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 31)), 40);
  return {_mm512_cvtepi64_ps(z)};
}

}  // namespace
}  // namespace shoal
