// The ten-bone travelling wave of a carangiform swimmer.
//
// Bone k (0 = head, 9 = tail) turns relative to its parent about the dorsal axis by
//   theta_k = s * A_k sin(phi - d_k) + bend_k,
// the seed's theta_i = A sin(omega t - d_i), with the phase phi integrated from the tail-beat
// frequency, an amplitude A_k and delay d_k per bone derived once from a published midline
// (see WaveShape), an amplitude scale s that grows with speed, and a bend into turns.
#pragma once

#include <array>

namespace shoal {

constexpr int kBoneCount = 10;

/// Fraction of the body length from the snout back to the fish's reference point (its
/// position, the armature origin): near the centre of mass, about where a fish turns.
constexpr double kSnoutOffset = 0.3;

/// Bone lengths as fractions of the body length, head to tail; they sum to 1 and shorten
/// toward the tail, where the seed places its control-point groups closer together.
std::array<double, kBoneCount> bone_length_fractions();

/// Per-bone amplitude (rad) and delay (rad) for a body of length 1, shared by every fish.
struct WaveShape {
  std::array<double, kBoneCount> amplitude{};
  std::array<double, kBoneCount> delay{};
};

/// The wave in the form the bulk kernel evaluates it (single precision): bone k turns by
/// scale (A_k (sin phi cos d_k - cos phi sin d_k)) + bend arc_k, with arc_k the arc length
/// (body lengths) between the midpoints of bone k and its parent (bone 0: from the snout).
struct WaveTable {
  float amplitude[kBoneCount];
  float cos_delay[kBoneCount];
  float sin_delay[kBoneCount];
  float arc[kBoneCount];
};
WaveTable make_wave_table(const WaveShape& wave);

/// Builds the wave for a tail-tip peak-to-peak swing of `tail_amplitude` body lengths and a
/// body wavelength of `wavelength` body lengths.
WaveShape make_wave_shape(double tail_amplitude, double wavelength);

/// Tail tip's lateral (+Y, to the fish's left) position in the fish frame, in body lengths, for
/// the given bone angles: forward kinematics over the unit-length chain (docs/conventions.md).
double tail_tip_lateral(const std::array<double, kBoneCount>& angles);

/// Peak-to-peak lateral swing of the tail tip over one period of a wave (body lengths).
double tail_swing(const WaveShape& wave);

}  // namespace shoal
