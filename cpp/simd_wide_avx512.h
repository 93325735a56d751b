// The kernels' wide pack on AVX-512 (F, VL, DQ, BW): eight doubles in one 512-bit register (D8),
// with the interface of simd_twin_impl.h's twins, lane for lane the same IEEE operations, so the
// same bits. Include after simd_pack_avx2.h, in a translation unit compiled for AVX-512
// (kernels_avx512.cpp).
//
// Why a path of its own when the CPU's 512-bit units may be two 256-bit halves (AMD Zen 4): the
// kernels' hot loops are bound by chains of latencies more than by the FP pipes (llvm-mca,
// znver3: stage B's loop 75 cycles a pack against a throughput bound of 43.5, stage C's closest
// points 106 against 48, the FP scheduler full most of the time). An instruction on eight
// double lanes takes one scheduler entry where two on four take two, and the eight-lane float
// packs, encoded for AVX-512, have 32 registers where AVX2 has 16 and spills. Measured in turns
// on one school, one thread (2026-12-21, three runs of 16 - 30 blocks a path): the step takes
// 0.91 - 0.93x the AVX2 path's time at 3,000 fish and 0.92 - 0.945x at 10,000 (medians).
// Stage B in sixteen float lanes (its sums still added eight lanes at a time, in list order)
// was built too and was no faster (minimum 231 ns a fish-step against 212), so the float packs
// stay eight lanes wide.
#pragma once

#if !defined(__AVX512F__) || !defined(__AVX512VL__) || !defined(__AVX512DQ__) || !defined(__AVX512BW__)
#error "simd_wide_avx512.h needs -mavx512f -mavx512vl -mavx512dq -mavx512bw"
#endif

#include <immintrin.h>

#include <cstdint>

#include "random_mix.h"

namespace shoal {
namespace {

struct D8 { __m512d v; };
struct MD8 { __mmask8 k; };

inline D8 splat_d8(double a) { return {_mm512_set1_pd(a)}; }
inline D8 load_d8(const float* p) { return {_mm512_cvtps_pd(_mm256_loadu_ps(p))}; }     // exact
inline void store_d8(float* p, D8 a) { _mm256_storeu_ps(p, _mm512_cvtpd_ps(a.v)); }  // round to nearest
inline D8 operator+(D8 a, D8 b) { return {_mm512_add_pd(a.v, b.v)}; }
inline D8 operator-(D8 a, D8 b) { return {_mm512_sub_pd(a.v, b.v)}; }
inline D8 operator*(D8 a, D8 b) { return {_mm512_mul_pd(a.v, b.v)}; }
inline D8 operator/(D8 a, D8 b) { return {_mm512_div_pd(a.v, b.v)}; }
inline D8 operator-(D8 a) { return {_mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a.v), _mm512_set1_epi64(INT64_MIN)))}; }
inline MD8 operator<(D8 a, D8 b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ)}; }
inline MD8 operator>(D8 a, D8 b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_GT_OQ)}; }
inline MD8 and_not(MD8 a, MD8 b) { return {__mmask8(a.k & ~b.k)}; }  // a & ~b
inline D8 select(MD8 m, D8 a, D8 b) { return {_mm512_mask_blend_pd(m.k, b.v, a.v)}; }  // m ? a : b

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
