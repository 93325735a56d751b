// Eight float lanes on baseline x86-64 (SSE2): a pair of 128-bit registers.
//
// The same interface as simd_pack_avx2.h, lane for lane, with the same IEEE operation per lane,
// so a kernel written against it gives the same bits on either path. SSE2 has no variable
// shuffle or gather, so those are done lane by lane from memory: the values are the same.
//
// Everything is in an anonymous namespace: each translation unit gets its own copy.
#pragma once

#include <emmintrin.h>

#include <cstdint>

#include "random.h"  // its inline functions may be compiled here: this is the baseline's flags

namespace shoal {
namespace {

struct F8 { __m128 lo, hi; };
struct M8 { __m128 lo, hi; };  // all ones or all zeros per lane

inline F8 splat(float a) { return {_mm_set1_ps(a), _mm_set1_ps(a)}; }
inline F8 load(const float* p) { return {_mm_loadu_ps(p), _mm_loadu_ps(p + 4)}; }
inline void store(float* p, F8 a) {
  _mm_storeu_ps(p, a.lo);
  _mm_storeu_ps(p + 4, a.hi);
}
inline F8 operator+(F8 a, F8 b) { return {_mm_add_ps(a.lo, b.lo), _mm_add_ps(a.hi, b.hi)}; }
inline F8 operator-(F8 a, F8 b) { return {_mm_sub_ps(a.lo, b.lo), _mm_sub_ps(a.hi, b.hi)}; }
inline F8 operator*(F8 a, F8 b) { return {_mm_mul_ps(a.lo, b.lo), _mm_mul_ps(a.hi, b.hi)}; }
inline F8 operator/(F8 a, F8 b) { return {_mm_div_ps(a.lo, b.lo), _mm_div_ps(a.hi, b.hi)}; }
inline F8 operator-(F8 a) {
  const __m128 sign = _mm_set1_ps(-0.0f);
  return {_mm_xor_ps(a.lo, sign), _mm_xor_ps(a.hi, sign)};
}
inline F8 sqrt(F8 a) { return {_mm_sqrt_ps(a.lo), _mm_sqrt_ps(a.hi)}; }
inline F8 truncate(F8 a) {  // toward zero, for |a| < 2^31
  return {_mm_cvtepi32_ps(_mm_cvttps_epi32(a.lo)), _mm_cvtepi32_ps(_mm_cvttps_epi32(a.hi))};
}
// frexp for positive normal a: the mantissa in [0.5, 1), and the exponent, as a float.
inline F8 split_exponent(F8 a, F8* exponent) {
  const __m128i mantissa_bits = _mm_set1_epi32(0x807fffff), half = _mm_set1_epi32(0x3f000000);
  const __m128i lo = _mm_castps_si128(a.lo), hi = _mm_castps_si128(a.hi);
  const __m128i bias = _mm_set1_epi32(126);
  *exponent = {_mm_cvtepi32_ps(_mm_sub_epi32(_mm_srli_epi32(lo, 23), bias)),
               _mm_cvtepi32_ps(_mm_sub_epi32(_mm_srli_epi32(hi, 23), bias))};
  return {_mm_castsi128_ps(_mm_or_si128(_mm_and_si128(lo, mantissa_bits), half)),
          _mm_castsi128_ps(_mm_or_si128(_mm_and_si128(hi, mantissa_bits), half))};
}
// std::min / std::max semantics: min(a, b) = b < a ? b : a, max(a, b) = a < b ? b : a.
inline F8 min(F8 a, F8 b) { return {_mm_min_ps(b.lo, a.lo), _mm_min_ps(b.hi, a.hi)}; }
inline F8 max(F8 a, F8 b) { return {_mm_max_ps(b.lo, a.lo), _mm_max_ps(b.hi, a.hi)}; }
inline M8 operator<(F8 a, F8 b) { return {_mm_cmplt_ps(a.lo, b.lo), _mm_cmplt_ps(a.hi, b.hi)}; }
inline M8 operator<=(F8 a, F8 b) { return {_mm_cmple_ps(a.lo, b.lo), _mm_cmple_ps(a.hi, b.hi)}; }
inline M8 operator>(F8 a, F8 b) { return {_mm_cmpgt_ps(a.lo, b.lo), _mm_cmpgt_ps(a.hi, b.hi)}; }
inline M8 operator>=(F8 a, F8 b) { return {_mm_cmpge_ps(a.lo, b.lo), _mm_cmpge_ps(a.hi, b.hi)}; }
inline M8 operator!=(F8 a, F8 b) { return {_mm_cmpneq_ps(a.lo, b.lo), _mm_cmpneq_ps(a.hi, b.hi)}; }
inline M8 operator&(M8 a, M8 b) { return {_mm_and_ps(a.lo, b.lo), _mm_and_ps(a.hi, b.hi)}; }
inline M8 operator|(M8 a, M8 b) { return {_mm_or_ps(a.lo, b.lo), _mm_or_ps(a.hi, b.hi)}; }
inline M8 and_not(M8 a, M8 b) { return {_mm_andnot_ps(b.lo, a.lo), _mm_andnot_ps(b.hi, a.hi)}; }  // a & ~b
inline F8 select(M8 m, F8 a, F8 b) {  // m ? a : b
  return {_mm_or_ps(_mm_and_ps(m.lo, a.lo), _mm_andnot_ps(m.lo, b.lo)),
          _mm_or_ps(_mm_and_ps(m.hi, a.hi), _mm_andnot_ps(m.hi, b.hi))};
}
inline F8 keep(M8 m, F8 a) { return {_mm_and_ps(m.lo, a.lo), _mm_and_ps(m.hi, a.hi)}; }  // m ? a : +0, the bits of select(m, a, +0)
// Eight ints carried in a float pack as their bits, which only select may touch (no float
// arithmetic or comparison: they may be denormals).
inline F8 load_bits(const int* p) {
  return {_mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p))),
          _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 4)))};
}
inline void store_bits(int* p, F8 a) {
  _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm_castps_si128(a.lo));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(p + 4), _mm_castps_si128(a.hi));
}
inline int bits(M8 m) { return _mm_movemask_ps(m.lo) | (_mm_movemask_ps(m.hi) << 4); }
// The lanes summed in the fixed order ((0 + 1) + (2 + 3)) + ((4 + 5) + (6 + 7)).
inline float lane_sum(F8 a) {
  __m128 lo = _mm_add_ps(a.lo, _mm_shuffle_ps(a.lo, a.lo, 0xB1));  // lane 2k: 2k + (2k + 1)
  __m128 hi = _mm_add_ps(a.hi, _mm_shuffle_ps(a.hi, a.hi, 0xB1));
  lo = _mm_add_ps(lo, _mm_shuffle_ps(lo, lo, 0x4E));  // lane 0: (0 + 1) + (2 + 3)
  hi = _mm_add_ps(hi, _mm_shuffle_ps(hi, hi, 0x4E));
  return _mm_cvtss_f32(_mm_add_ss(lo, hi));
}
// Eight packs' lane sums at once, lane k lane_sum(a[k]).
inline F8 lane_sums(const F8 a[8]) {
  alignas(16) float sum[8];
  for (int k = 0; k < 8; ++k) sum[k] = lane_sum(a[k]);
  return {_mm_load_ps(sum), _mm_load_ps(sum + 4)};
}
inline float lane_min(F8 a) {  // exact, so the order of the pairwise minima does not matter
  __m128 m = _mm_min_ps(a.lo, a.hi);
  m = _mm_min_ps(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(_mm_min_ss(m, _mm_shuffle_ps(m, m, 1)));
}
inline M8 lanes_below(int k) {  // lane l is set when l < k
  const __m128i n = _mm_set1_epi32(k);
  return {_mm_castsi128_ps(_mm_cmpgt_epi32(n, _mm_setr_epi32(0, 1, 2, 3))),
          _mm_castsi128_ps(_mm_cmpgt_epi32(n, _mm_setr_epi32(4, 5, 6, 7)))};
}
// Record l of the gathers below starts offset[l] bytes past `records`, as in simd_pack_avx2.h.
inline const float* record_at(const char* records, int offset) {
  return reinterpret_cast<const float*>(records + offset);
}
// The first three floats (the position) of eight 8-float records as three packs: half-record
// loads and a 4 x 4 transpose for each four lanes.
inline void gather_positions(const char* records, const int* offset, F8 out[3]) {
  for (int lanes = 0; lanes < 2; ++lanes) {
    __m128 a = _mm_loadu_ps(record_at(records, offset[4 * lanes + 0]));
    __m128 b = _mm_loadu_ps(record_at(records, offset[4 * lanes + 1]));
    __m128 c = _mm_loadu_ps(record_at(records, offset[4 * lanes + 2]));
    __m128 d = _mm_loadu_ps(record_at(records, offset[4 * lanes + 3]));
    _MM_TRANSPOSE4_PS(a, b, c, d);
    (lanes ? out[0].hi : out[0].lo) = a;
    (lanes ? out[1].hi : out[1].lo) = b;
    (lanes ? out[2].hi : out[2].lo) = c;
  }
}

// Eight 8-float records as eight packs: out[f] lane l is field f of record l. Each record's
// two halves loaded whole, then four 4 x 4 transposes.
inline void gather_records(const char* records, const int* offset, F8 out[8]) {
  for (int half = 0; half < 2; ++half) {      // fields 0-3, then 4-7
    for (int lanes = 0; lanes < 2; ++lanes) {  // records 0-3, then 4-7
      __m128 a = _mm_loadu_ps(record_at(records, offset[4 * lanes + 0]) + 4 * half);
      __m128 b = _mm_loadu_ps(record_at(records, offset[4 * lanes + 1]) + 4 * half);
      __m128 c = _mm_loadu_ps(record_at(records, offset[4 * lanes + 2]) + 4 * half);
      __m128 d = _mm_loadu_ps(record_at(records, offset[4 * lanes + 3]) + 4 * half);
      _MM_TRANSPOSE4_PS(a, b, c, d);
      __m128* field[4];
      for (int f = 0; f < 4; ++f) field[f] = lanes ? &out[4 * half + f].hi : &out[4 * half + f].lo;
      *field[0] = a;
      *field[1] = b;
      *field[2] = c;
      *field[3] = d;
    }
  }
}
// The other way: eight packs as eight 8-float records, field f of record l from in[f] lane l,
// each written at records + offset[l], lane by lane.
inline void scatter_records(char* records, const int* offset, const F8 in[8]) {
  alignas(16) float field[8][8];
  for (int f = 0; f < 8; ++f) store(field[f], in[f]);
  for (int l = 0; l < 8; ++l) {
    float* const record = reinterpret_cast<float*>(records + offset[l]);
    for (int f = 0; f < 8; ++f) record[f] = field[f][l];
  }
}

// Left-packing: the lanes whose bit is set in `mask`, in lane order, written to dst[0..].
struct PackLanes {
  int mask;
};
inline PackLanes pack_permutation(int mask) { return {mask}; }
inline void pack_store(float* dst, F8 a, PackLanes p) {
  alignas(16) float lane[8];
  store(lane, a);
  int n = 0;
  for (int m = p.mask; m; m &= m - 1) dst[n++] = lane[__builtin_ctz(m)];
}
inline void pack_store_ints(int* dst, const int* src, PackLanes p) {  // src[0..8) left-packed
  int n = 0;
  for (int m = p.mask; m; m &= m - 1) dst[n++] = src[__builtin_ctz(m)];
}
inline void fill_ints(int* dst, int value) {  // dst[0..8) = value
  _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), _mm_set1_epi32(value));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + 4), _mm_set1_epi32(value));
}
// (base + lane) << shift of the lanes packed: the record offsets of slots base + lane.
inline void pack_store_index(int* dst, int base, PackLanes p, int shift) {
  int n = 0;
  for (int m = p.mask; m; m &= m - 1) dst[n++] = (base + __builtin_ctz(m)) << shift;
}

// Eight lanes of float(mix64(key[l] ^ salt) >> 40) (24-bit integers, exact in float), lane by
// lane: SSE2 has no 64-bit multiply.
inline F8 bits24_lanes(const std::uint64_t* key, std::uint64_t salt) {
  alignas(16) float out[8];
  for (int l = 0; l < 8; ++l) out[l] = float(mix64(key[l] ^ salt) >> 40);
  return load(out);
}

}  // namespace
}  // namespace shoal
