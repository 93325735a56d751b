// The ten-bone wave in bulk, written once against the SIMD pack interface and compiled once
// per path (see neighbour_kernel_impl.h). Internal linkage throughout.
//
// Bone k turns by theta_k = s A_k sin(phi - d_k) + bend arc_k (swim_wave.h). Expanded,
// sin(phi - d_k) = sin phi cos d_k - cos phi sin d_k: one sine and cosine per fish, eight fish
// at a time, instead of ten sines.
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

void wave_angles_impl(const float* phase, const float* scale, const float* bend, int count, const float* amplitude,
                      const float* cos_delay, const float* sin_delay, const float* arc, float* out) {
  constexpr int kBones = 10;
  alignas(32) float s[8], c[8], padded[8];
  for (int i0 = 0; i0 < count; i0 += 8) {
    const int lanes = count - i0 < 8 ? count - i0 : 8;
    for (int l = 0; l < 8; ++l) padded[l] = l < lanes ? phase[i0 + l] : 0.0f;
    F8 sv, cv;
    sin_cos(load(padded), &sv, &cv);
    store(s, sv);
    store(c, cv);
    for (int l = 0; l < lanes; ++l) {
      const int i = i0 + l;
      float* angles = out + kBones * i;
      for (int k = 0; k < kBones; ++k) {
        angles[k] = (scale[i] * amplitude[k]) * (s[l] * cos_delay[k] - c[l] * sin_delay[k]) + bend[i] * arc[k];
      }
    }
  }
}

}  // namespace
}  // namespace shoal
