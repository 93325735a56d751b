// A block of fish laid out for the locomotion kernel, and the constants the kernel shares with
// motion.h. No GLM here: the kernels' translation units, compiled for AVX2, include this, and
// must not instantiate inline code that the rest of the program could link to.
#pragma once

namespace shoal {

struct Kinematics;
struct FishTraits;

/// 2 pi, in float.
constexpr float kTwoPi = 6.283185307179586f;

/// Below this speed (body lengths a second) a fish turns as if it swam this fast: it can still
/// turn on the spot, but no faster than the turn-radius limit allows at this speed.
constexpr float kTurningSpeedFloor = 0.05f;

/// A block of fish that one substep advances together, struct of arrays, a fish to a lane: the
/// state in (`position` .. `turning_round`), and out again, advanced; with each fish's length
/// and swimming number, its allocated steering (m/s^2) and its heading-noise sample (two
/// standard normal numbers). The kernel (Kernels::integrate, motion_kernel_impl.h) runs eight
/// lanes at a time; `pad` fills the lanes past the last fish with copies of the first.
struct MotionBlock {
  static constexpr int kLanes = 64;  // a multiple of 8
  alignas(32) float position[3][kLanes];  // m
  alignas(32) float heading[3][kLanes];   // unit
  alignas(32) float speed[kLanes];        // m/s
  alignas(32) float phase[kLanes];        // rad
  alignas(32) float yaw_rate[kLanes];     // rad/s
  alignas(32) float turning_round[kLanes];
  alignas(32) float length[kLanes];           // m
  alignas(32) float swimming_number[kLanes];  // Sw
  alignas(32) float steering[3][kLanes];      // m/s^2
  alignas(32) float noise_left[kLanes];
  alignas(32) float noise_up[kLanes];

  void set(int lane, const Kinematics& now, const FishTraits& fish, const float steering_m_s2[3],
           float noise_left_sample, float noise_up_sample);
  Kinematics get(int lane) const;
  void pad(int count);
};

}  // namespace shoal
