// Elementary functions on eight float lanes, for the kernels (compiled once per path with them,
// internal linkage): float operations only, the same on either path, so results do not depend
// on the path. The algorithms are Cephes' single-precision ones (Moshier, Methods and Programs
// for Mathematical Functions, 1989; the Cephes library's sinf, cosf, logf and atanf): a range
// reduction, then a minimax polynomial. tests/test_kernels.py checks them against numpy.
//
// Why not a library: SLEEF is the vector math library made for this, but Debian ships it only
// as a shared library, and the module the add-on installs into Blender must load on any
// x86-64 machine with nothing else installed; glibc's vector functions (libmvec) are AVX2-only
// and not the same bits as the baseline path.
#pragma once

namespace shoal {
namespace {

// sin and cos of x, to about an ulp for |x| < 8192 (Cephes sinf/cosf: reduction by pi/4 in
// three parts, then the minimax polynomials on [-pi/4, pi/4]), in float operations only.
inline void sin_cos(F8 x, F8* out_sin, F8* out_cos) {
  const F8 zero = splat(0.0f), half = splat(0.5f), one = splat(1.0f), two = splat(2.0f);
  const M8 negative = x < zero;
  const F8 ax = select(negative, -x, x);
  // The octant, rounded up to even: y = 2 q with q the quadrant, 0..3 after wrapping.
  const F8 t = truncate(ax * splat(1.27323954473516f));
  const F8 y = t + (t - two * truncate(t * half));
  const F8 q = y * half - splat(4.0f) * truncate(y * splat(0.125f));
  const F8 r = ((ax - y * splat(0.78515625f)) - y * splat(2.4187564849853515625e-4f)) - y * splat(3.77489497744594108e-8f);
  const F8 z = r * r;
  const F8 s = ((splat(-1.9515295891e-4f) * z + splat(8.3321608736e-3f)) * z - splat(1.6666654611e-1f)) * z * r + r;
  const F8 c = ((splat(2.443315711809948e-5f) * z - splat(1.388731625493765e-3f)) * z + splat(4.166664568298827e-2f)) * z * z -
               half * z + one;
  const M8 odd = ((q > half) & (q < splat(1.5f))) | (q > splat(2.5f));
  const F8 sine = select(odd, c, s);
  const F8 cosine = select(odd, s, c);
  const M8 sine_negative = q > splat(1.5f);
  const M8 cosine_negative = (q > half) & (q < splat(2.5f));
  const F8 signed_sine = select(sine_negative, -sine, sine);
  *out_sin = select(negative, -signed_sine, signed_sine);
  *out_cos = select(cosine_negative, -cosine, cosine);
}

// ln x for positive normal x, to about an ulp (Cephes logf): x = m 2^e with m in [sqrt(1/2),
// sqrt(2)), ln x = ln m + e ln 2, ln(1 + t) for t = m - 1 by a polynomial, ln 2 in two parts.
inline F8 log_pack(F8 x) {
  const F8 one = splat(1.0f);
  F8 e;
  F8 m = split_exponent(x, &e);  // m in [0.5, 1)
  const M8 low = m < splat(0.707106781186547524f);
  e = select(low, e - one, e);
  const F8 t = select(low, (m + m) - one, m - one);
  const F8 z = t * t;
  F8 p = splat(7.0376836292e-2f);
  p = p * t + splat(-1.1514610310e-1f);
  p = p * t + splat(1.1676998740e-1f);
  p = p * t + splat(-1.2420140846e-1f);
  p = p * t + splat(1.4249322787e-1f);
  p = p * t + splat(-1.6668057665e-1f);
  p = p * t + splat(2.0000714765e-1f);
  p = p * t + splat(-2.4999993993e-1f);
  p = p * t + splat(3.3333331174e-1f);
  F8 y = (p * t) * z;
  y = y + splat(-2.12194440e-4f) * e;
  y = y - splat(0.5f) * z;
  return (t + y) + splat(0.693359375f) * e;
}

// atan2(y, x) in (-pi, pi], to about two ulp (Cephes atanf of y / x, reduced by tan(pi/8) and
// tan(3 pi/8), then the quadrant): 0 for (0, 0), +-pi/2 for x = 0.
inline F8 atan2_pack(F8 y, F8 x) {
  const F8 zero = splat(0.0f), one = splat(1.0f);
  const F8 pi = splat(3.14159265358979f), half_pi = splat(1.57079632679490f), quarter_pi = splat(0.78539816339745f);
  const M8 x_zero = and_not(zero <= zero, x != zero);
  const F8 ratio = y / select(x_zero, one, x);
  const M8 negative = ratio < zero;
  const F8 a = select(negative, -ratio, ratio);
  const M8 big = a > splat(2.414213562373095f);
  const M8 middle = and_not(a > splat(0.4142135623730950f), big);
  const F8 r = select(big, (-one) / a, select(middle, (a - one) / (a + one), a));
  const F8 base = select(big, half_pi, select(middle, quarter_pi, zero));
  const F8 z = r * r;
  const F8 p = ((((splat(8.05374449538e-2f) * z - splat(1.38776856032e-1f)) * z + splat(1.99777106478e-1f)) * z -
                 splat(3.33329491539e-1f)) *
                z) *
                   r +
               r;
  const F8 magnitude = base + p;
  const F8 atan = select(negative, -magnitude, magnitude);
  // The quadrant: atan(y / x) is in (-pi/2, pi/2); for x < 0 the angle is pi away.
  const F8 turned = select(x < zero, atan + select(y < zero, -pi, pi), atan);
  const F8 on_axis = select(y > zero, half_pi, select(y < zero, -half_pi, zero));
  return select(x_zero, on_axis, turned);
}

// For the tests: function 0 sin, 1 cos, 2 log, 3 atan2(y, x) of x[0, count) (and y), into out.
void elementary_impl(int function, const float* x, const float* y, int count, float* out) {
  alignas(32) float a[8], b[8], r[8];
  for (int i0 = 0; i0 < count; i0 += 8) {
    const int lanes = count - i0 < 8 ? count - i0 : 8;
    for (int l = 0; l < 8; ++l) {
      a[l] = l < lanes ? x[i0 + l] : 1.0f;
      b[l] = l < lanes && y != nullptr ? y[i0 + l] : 1.0f;
    }
    F8 s, c;
    switch (function) {
      case 0: sin_cos(load(a), &s, &c); store(r, s); break;
      case 1: sin_cos(load(a), &s, &c); store(r, c); break;
      case 2: store(r, log_pack(load(a))); break;
      default: store(r, atan2_pack(load(b), load(a))); break;
    }
    for (int l = 0; l < lanes; ++l) out[i0 + l] = r[l];
  }
}

}  // namespace
}  // namespace shoal
