// Two packs driven as one: every operation on a Twin is the same operation on each half, one
// after the other. The results are those of the two halves computed apart, to the bit.
//
// It lets a kernel be written for eight double lanes (D8, below) on every path: on AVX-512 they
// are one 512-bit register (simd_wide_avx512.h), here two packs of four. Two packs side by side
// run no faster than one after the other on AVX2 (stage C's closest points, 1.01x, bench/README.md),
// but no slower either.
//
// Include after simd_pack_baseline.h or simd_pack_avx2.h: the halves' operations are that path's.
#pragma once

namespace shoal {
namespace {

template <class P>
struct Twin {
  P lo, hi;
};

template <class P>
inline Twin<P> operator+(Twin<P> a, Twin<P> b) { return {a.lo + b.lo, a.hi + b.hi}; }
template <class P>
inline Twin<P> operator-(Twin<P> a, Twin<P> b) { return {a.lo - b.lo, a.hi - b.hi}; }
template <class P>
inline Twin<P> operator*(Twin<P> a, Twin<P> b) { return {a.lo * b.lo, a.hi * b.hi}; }
template <class P>
inline Twin<P> operator/(Twin<P> a, Twin<P> b) { return {a.lo / b.lo, a.hi / b.hi}; }
template <class P>
inline Twin<P> operator-(Twin<P> a) { return {-a.lo, -a.hi}; }
template <class P>
inline auto operator<(Twin<P> a, Twin<P> b) -> Twin<decltype(a.lo < b.lo)> { return {a.lo < b.lo, a.hi < b.hi}; }
template <class P>
inline auto operator>(Twin<P> a, Twin<P> b) -> Twin<decltype(a.lo > b.lo)> { return {a.lo > b.lo, a.hi > b.hi}; }
template <class M>
inline Twin<M> and_not(Twin<M> a, Twin<M> b) { return {and_not(a.lo, b.lo), and_not(a.hi, b.hi)}; }
template <class M, class P>
inline Twin<P> select(Twin<M> m, Twin<P> a, Twin<P> b) { return {select(m.lo, a.lo, b.lo), select(m.hi, a.hi, b.hi)}; }

// Eight double lanes as two packs of four.
using D8 = Twin<D4>;
using MD8 = Twin<MD4>;
inline D8 splat_d8(double a) { return {splat_d(a), splat_d(a)}; }
inline D8 load_d8(const float* p) { return {load_d(p), load_d(p + 4)}; }  // exact
inline void store_d8(float* p, D8 a) {  // round to nearest
  store_d(p, a.lo);
  store_d(p + 4, a.hi);
}

}  // namespace
}  // namespace shoal
