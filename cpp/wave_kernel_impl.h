// The ten-bone wave in bulk, written once against the SIMD pack interface and compiled once
// per path (see neighbour_kernel_impl.h). Internal linkage throughout.
//
// Bone k turns by theta_k = s A_k sin(phi - d_k) + bend arc_k (swim_wave.h). Expanded,
// sin(phi - d_k) = sin phi cos d_k - cos phi sin d_k: one sine and cosine per fish, eight fish
// at a time, instead of ten sines.
#pragma once

#include "simd_math_impl.h"  // sin_cos

namespace shoal {
namespace {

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
