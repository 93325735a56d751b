// Eight float lanes on AVX2: one 256-bit register.
//
// The same interface as simd_pack_baseline.h, lane for lane: every operation is one IEEE
// operation per lane (add, subtract, multiply, divide, square root, compare, select, convert),
// so a kernel written against it gives the same bits on either path. No fused multiply-add is
// used, on purpose: a*b+c rounded once differs from a*b rounded, then +c rounded.
//
// Include only from a translation unit compiled with -mavx2 (kernels_avx2.cpp, and
// kernels_avx512.cpp, where the compiler encodes the same operations for AVX-512). Everything is
// in an anonymous namespace: each translation unit gets its own copy, so the linker can never
// hand an AVX2 instruction to the baseline path.
#pragma once

#if !defined(__AVX2__)
#error "simd_pack_avx2.h needs -mavx2"
#endif

#include <immintrin.h>

#include <cstdint>

#include "random_mix.h"

namespace shoal {
namespace {

struct F8 { __m256 v; };
struct M8 { __m256 v; };  // all ones or all zeros per lane

inline F8 splat(float a) { return {_mm256_set1_ps(a)}; }
inline F8 load(const float* p) { return {_mm256_loadu_ps(p)}; }
inline void store(float* p, F8 a) { _mm256_storeu_ps(p, a.v); }
inline F8 operator+(F8 a, F8 b) { return {_mm256_add_ps(a.v, b.v)}; }
inline F8 operator-(F8 a, F8 b) { return {_mm256_sub_ps(a.v, b.v)}; }
inline F8 operator*(F8 a, F8 b) { return {_mm256_mul_ps(a.v, b.v)}; }
inline F8 operator/(F8 a, F8 b) { return {_mm256_div_ps(a.v, b.v)}; }
inline F8 operator-(F8 a) { return {_mm256_xor_ps(a.v, _mm256_set1_ps(-0.0f))}; }
inline F8 sqrt(F8 a) { return {_mm256_sqrt_ps(a.v)}; }
inline F8 truncate(F8 a) {  // toward zero, for |a| < 2^31
  return {_mm256_cvtepi32_ps(_mm256_cvttps_epi32(a.v))};
}
// frexp for positive normal a: the mantissa in [0.5, 1), and the exponent, as a float.
inline F8 split_exponent(F8 a, F8* exponent) {
  const __m256i bits_of_a = _mm256_castps_si256(a.v);
  *exponent = {_mm256_cvtepi32_ps(_mm256_sub_epi32(_mm256_srli_epi32(bits_of_a, 23), _mm256_set1_epi32(126)))};
  return {_mm256_castsi256_ps(
      _mm256_or_si256(_mm256_and_si256(bits_of_a, _mm256_set1_epi32(0x807fffff)), _mm256_set1_epi32(0x3f000000)))};
}
// std::min / std::max semantics: min(a, b) = b < a ? b : a, max(a, b) = a < b ? b : a.
inline F8 min(F8 a, F8 b) { return {_mm256_min_ps(b.v, a.v)}; }
inline F8 max(F8 a, F8 b) { return {_mm256_max_ps(b.v, a.v)}; }
inline M8 operator<(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)}; }
inline M8 operator<=(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)}; }
inline M8 operator>(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
inline M8 operator>=(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)}; }
inline M8 operator!=(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_NEQ_UQ)}; }
inline M8 operator&(M8 a, M8 b) { return {_mm256_and_ps(a.v, b.v)}; }
inline M8 operator|(M8 a, M8 b) { return {_mm256_or_ps(a.v, b.v)}; }
inline M8 and_not(M8 a, M8 b) { return {_mm256_andnot_ps(b.v, a.v)}; }  // a & ~b
inline F8 select(M8 m, F8 a, F8 b) { return {_mm256_blendv_ps(b.v, a.v, m.v)}; }  // m ? a : b
inline F8 keep(M8 m, F8 a) { return {_mm256_and_ps(m.v, a.v)}; }  // m ? a : +0, the bits of select(m, a, +0)
// Eight ints carried in a float pack as their bits, which only select may touch (no float
// arithmetic or comparison: they may be denormals).
inline F8 load_bits(const int* p) { return {_mm256_castsi256_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)))}; }
inline void store_bits(int* p, F8 a) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), _mm256_castps_si256(a.v)); }
inline int bits(M8 m) { return _mm256_movemask_ps(m.v); }
// The lanes summed in the fixed order ((0 + 1) + (2 + 3)) + ((4 + 5) + (6 + 7)).
inline float lane_sum(F8 a) {
  __m256 t = _mm256_add_ps(a.v, _mm256_permute_ps(a.v, 0xB1));  // lane 2k: 2k + (2k + 1)
  t = _mm256_add_ps(t, _mm256_permute_ps(t, 0x4E));              // lane 4k: (4k + 4k+1) + (4k+2 + 4k+3)
  return _mm_cvtss_f32(_mm_add_ss(_mm256_castps256_ps128(t), _mm256_extractf128_ps(t, 1)));
}
// Eight packs' lane sums at once, lane k lane_sum(a[k]) to the bit: the same pairs added in the
// same order (horizontal adds, then the halves).
inline F8 lane_sums(const F8 a[8]) {
  const __m256 s01 = _mm256_hadd_ps(a[0].v, a[1].v), s23 = _mm256_hadd_ps(a[2].v, a[3].v);
  const __m256 s45 = _mm256_hadd_ps(a[4].v, a[5].v), s67 = _mm256_hadd_ps(a[6].v, a[7].v);
  const __m256 s03 = _mm256_hadd_ps(s01, s23), s47 = _mm256_hadd_ps(s45, s67);  // halves' sums
  return {_mm256_add_ps(_mm256_permute2f128_ps(s03, s47, 0x20), _mm256_permute2f128_ps(s03, s47, 0x31))};
}
inline float lane_min(F8 a) {  // exact, so the order of the pairwise minima does not matter
  __m128 m = _mm_min_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
  m = _mm_min_ps(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(_mm_min_ss(m, _mm_shuffle_ps(m, m, 1)));
}
inline M8 lanes_below(int k) {  // lane l is set when l < k
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(k), iota))};
}
// Record l of the gathers below starts offset[l] bytes past `records` (8 floats a record), so
// each load's address is one register plus another, with no index arithmetic.
inline const float* record_at(const char* records, int offset) {
  return reinterpret_cast<const float*>(records + offset);
}
// The first three floats (the position) of eight 8-float records as three packs: half-record
// loads and a 4 x 4 transpose in each 128-bit half.
inline void gather_positions(const char* records, const int* offset, F8 out[3]) {
  __m256 a[4];
  for (int l = 0; l < 4; ++l) {
    a[l] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(record_at(records, offset[l]))),
                                _mm_loadu_ps(record_at(records, offset[l + 4])), 1);
  }
  const __m256 t0 = _mm256_unpacklo_ps(a[0], a[1]), t1 = _mm256_unpackhi_ps(a[0], a[1]);
  const __m256 t2 = _mm256_unpacklo_ps(a[2], a[3]), t3 = _mm256_unpackhi_ps(a[2], a[3]);
  out[0].v = _mm256_shuffle_ps(t0, t2, 0x44);
  out[1].v = _mm256_shuffle_ps(t0, t2, 0xEE);
  out[2].v = _mm256_shuffle_ps(t1, t3, 0x44);
}

// An 8 x 8 transpose in registers: afterwards r[i] lane j is what r[j] lane i was.
inline void transpose8(__m256 r[8]) {
  // Pairs of records interleaved, then fours, within each 128-bit half...
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xEE);
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  // ...then records 0-3 and 4-7 joined: the low halves hold fields 0-3, the high ones 4-7.
  r[0] = _mm256_permute2f128_ps(u0, u4, 0x20);
  r[1] = _mm256_permute2f128_ps(u1, u5, 0x20);
  r[2] = _mm256_permute2f128_ps(u2, u6, 0x20);
  r[3] = _mm256_permute2f128_ps(u3, u7, 0x20);
  r[4] = _mm256_permute2f128_ps(u0, u4, 0x31);
  r[5] = _mm256_permute2f128_ps(u1, u5, 0x31);
  r[6] = _mm256_permute2f128_ps(u2, u6, 0x31);
  r[7] = _mm256_permute2f128_ps(u3, u7, 0x31);
}
// Eight 8-float records as eight packs: out[f] lane l is field f of record l. Eight loads and
// an 8 x 8 transpose, in place of eight gathers.
inline void gather_records(const char* records, const int* offset, F8 out[8]) {
  __m256 r[8];
  for (int l = 0; l < 8; ++l) r[l] = _mm256_loadu_ps(record_at(records, offset[l]));
  transpose8(r);
  for (int f = 0; f < 8; ++f) out[f].v = r[f];
}
// The other way: eight packs as eight 8-float records, field f of record l from in[f] lane l,
// each written whole at records + offset[l] (gather_records' transpose is its own inverse).
inline void scatter_records(char* records, const int* offset, const F8 in[8]) {
  __m256 r[8];
  for (int f = 0; f < 8; ++f) r[f] = in[f].v;
  transpose8(r);
  for (int l = 0; l < 8; ++l) _mm256_storeu_ps(reinterpret_cast<float*>(records + offset[l]), r[l]);
}

// Left-packing: the lanes whose bit is set in `mask`, in lane order, written to dst[0..]; up
// to eight values are written whatever the mask, so dst needs room for eight.
// The table is built at compile time (constexpr): nothing in this translation unit may run
// before the CPU has been checked for AVX2, not even a static initialiser.
struct PackTable {
  alignas(64) std::uint8_t lanes[256][8]{};
  constexpr PackTable() {
    for (int m = 0; m < 256; ++m) {
      int n = 0;
      for (int l = 0; l < 8; ++l) {
        if (m & (1 << l)) lanes[m][n++] = std::uint8_t(l);
      }
    }
  }
};
constexpr PackTable kPackTable;

inline __m256i pack_permutation(int mask) {
  return _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kPackTable.lanes[mask])));
}
inline void pack_store(float* dst, F8 a, __m256i permutation) {
  _mm256_storeu_ps(dst, _mm256_permutevar8x32_ps(a.v, permutation));
}
inline void pack_store_ints(int* dst, const int* src, __m256i permutation) {  // src[0..8) left-packed
  const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst), _mm256_permutevar8x32_epi32(v, permutation));
}
inline void fill_ints(int* dst, int value) {  // dst[0..8) = value
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst), _mm256_set1_epi32(value));
}
// (base + lane) << shift of the lanes packed: the record offsets of slots base + lane.
inline void pack_store_index(int* dst, int base, __m256i permutation, int shift) {
  const __m256i index = _mm256_add_epi32(_mm256_set1_epi32(base), permutation);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst), _mm256_slli_epi32(index, shift));
}

#if !defined(__AVX512DQ__)  // AVX-512 has a 64-bit multiply: simd_wide_avx512.h's bits24_lanes
// a * b mod 2^64 in each of four 64-bit lanes, from 32 x 32 -> 64-bit products: AVX2 has no
// 64-bit multiply. With a = a1 2^32 + a0, b likewise: a0 b0 + (a1 b0 + a0 b1) 2^32.
inline __m256i multiply_lanes(__m256i a, std::uint64_t b) {
  const __m256i b0 = _mm256_set1_epi64x(static_cast<long long>(b & 0xffffffffu));
  const __m256i b1 = _mm256_set1_epi64x(static_cast<long long>(b >> 32));
  const __m256i cross = _mm256_add_epi64(_mm256_mul_epu32(_mm256_srli_epi64(a, 32), b0), _mm256_mul_epu32(a, b1));
  return _mm256_add_epi64(_mm256_mul_epu32(a, b0), _mm256_slli_epi64(cross, 32));
}
// random.h's mix64 of (key ^ salt), shifted right 40 bits, in four lanes.
inline __m256i mixed_top24(const std::uint64_t* key, std::uint64_t salt) {
  __m256i z = _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(key)),
                               _mm256_set1_epi64x(static_cast<long long>(salt)));
  z = multiply_lanes(_mm256_xor_si256(z, _mm256_srli_epi64(z, 30)), kMixMultiplier1);
  z = multiply_lanes(_mm256_xor_si256(z, _mm256_srli_epi64(z, 27)), kMixMultiplier2);
  return _mm256_srli_epi64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 31)), 40);
}
// Eight lanes of float(mix64(key[l] ^ salt) >> 40): 24-bit integers, exact in float.
inline F8 bits24_lanes(const std::uint64_t* key, std::uint64_t salt) {
  const __m256i low_words = _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6);  // each lane's value fits its low word
  const __m256i a = _mm256_permutevar8x32_epi32(mixed_top24(key, salt), low_words);
  const __m256i b = _mm256_permutevar8x32_epi32(mixed_top24(key + 4, salt), low_words);
  return {_mm256_cvtepi32_ps(_mm256_permute2x128_si256(a, b, 0x20))};
}
#endif

}  // namespace
}  // namespace shoal
