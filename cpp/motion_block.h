// A block of fish laid out for the locomotion kernel, and the constants the kernel shares with
// motion.h. No GLM here: the kernels' translation units, compiled for AVX2, include this, and
// must not instantiate inline code that the rest of the program could link to.
#pragma once

#include <cstdint>

namespace shoal {

struct Kinematics;
struct FishTraits;

/// 2 pi, in float.
constexpr float kTwoPi = 6.283185307179586f;

/// Below this speed (body lengths a second) a fish turns as if it swam this fast: it can still
/// turn on the spot, but no faster than the turn-radius limit allows at this speed.
constexpr float kTurningSpeedFloor = 0.05f;

/// A fast start, the C-start escape (Eaton et al. 1977; Domenici & Blake 1997): set off, all or
/// none, when a predator's surface comes within startle_distance (surroundings.h, flee), it
/// lasts this long. In it the body bends into a C and turns away within about 20 ms (stage 1),
/// then strokes off (stage 2): 0.5 - 1.5 L in the first 100 ms.
constexpr float kFastStartTime = 0.1f;  // s
/// How fast a fish in a fast start may turn, instead of max_turn_rate and the routine turn
/// radius, and how hard it turns toward its escape heading (rad/s per radian left to turn):
/// stage 1 turns at thousands of degrees a second (Domenici & Blake 1997); 100 rad/s (5,700
/// degrees a second) turns a fish through 115 degrees in 20 ms.
constexpr float kFastStartTurnRate = 100.0f;  // rad/s

/// A block of fish that one substep advances together, struct of arrays, a fish to a lane, for
/// the kernels of simd_path.h, which run eight lanes at a time: what each fish senses, the
/// steering it asks for and is allocated (Kernels::steer, Kernels::allocate,
/// steering_kernel_impl.h), and its state, advanced in place (Kernels::integrate,
/// motion_kernel_impl.h). The kernels run over whole packs of eight: `pad` fills the inputs of the
/// lanes past the last fish with copies of the first, so that they compute finite numbers.
struct MotionBlock {
  static constexpr int kLanes = 64;  // a multiple of 8
  // The state, in and out: kStateFloats arrays, in the order of Kinematics' floats (motion.h),
  // kLanes apart from state() (motion.cpp checks), which Kernels::load_state and store_state
  // copy eight fish at a time.
  static constexpr int kStateFloats = 13;
  alignas(32) float position[3][kLanes];  // m
  alignas(32) float heading[3][kLanes];   // unit
  alignas(32) float speed[kLanes];        // m/s
  alignas(32) float phase[kLanes];        // rad
  alignas(32) float yaw_rate[kLanes];     // rad/s
  alignas(32) float turning_round[kLanes];
  alignas(32) float fast_start[kLanes];  // s left of the fish's fast start, 0 if none
  alignas(32) float wander_rate[2][kLanes];  // rad/s, the random turn rate, left and up
  alignas(32) float length[kLanes];           // m
  alignas(32) float swimming_number[kLanes];  // Sw
  // What the fish senses of its neighbours, written here by the neighbour kernel (senses(),
  // SenseField, neighbour_kernel.h).
  alignas(32) float nearest_offset[3][kLanes];  // m
  alignas(32) float nearest_distance2[kLanes];  // m^2
  alignas(32) float personal_space[3][kLanes];
  alignas(32) float separation[3][kLanes];  // m, added to the position
  alignas(32) float heading_sum[3][kLanes];
  alignas(32) float spring_sum[3][kLanes];  // m
  alignas(32) float visible[kLanes];        // a count, exact in float
  alignas(32) float sensed[kLanes];         // a count, exact in float
  // Where the fish's centring force starts: the school's centre and, lane by lane, the radius
  // (m) within which the force is slack (School::centring_slack: infinite for a fish that an
  // obstacle hides the centre from).
  float centre[3];  // m
  alignas(32) float centring_slack[kLanes];
  // The requests (m/s^2) in the order allocation takes them, and what is allocated.
  enum Request { kBoundary, kFlee, kCollision, kAlignment, kSchooling, kGoal, kRequests };
  alignas(32) float request[kRequests][3][kLanes];
  // The acceleration budget above max_acceleration (L/s^2): a startled fish's fast start
  // (flee, surroundings.h); 0 for a fish no predator threatens.
  alignas(32) float escape_budget[kLanes];
  alignas(32) float steering[3][kLanes];
  // The random turn's noise, which the locomotion kernel draws (motion_kernel_impl.h,
  // wander_uniforms) from each fish's stream key (random.h's stream_key) and the substep's
  // counters: noise_draws pairs of uniform numbers, each pair from two consecutive counters,
  // noise_salt[k] the k-th counter times kCounterSpread (random_mix.h). 0 draws: no random turn;
  // 1: the turn rate's (left, up); 2: for a persistent turn (wander_time > 0) its mean's own
  // part too.
  alignas(64) std::uint64_t wander_key[kLanes];
  std::uint64_t noise_salt[4];
  int noise_draws;

  /// Where the neighbour kernel writes the block's lanes' sums (neighbour_kernel.h, SenseField):
  /// nearest_offset to sensed, which lie in that order, kLanes apart (motion.cpp checks).
  float* senses() { return &nearest_offset[0][0]; }
  float* state() { return &position[0][0]; }
  const float* state() const { return &position[0][0]; }
  /// Lane `lane`'s state (or Kernels::load_state for eight fish at a time).
  void set_state(int lane, const Kinematics& now);
  /// Lane `lane`'s traits and random-turn stream key (what it senses is already there).
  void set_fish(int lane, const FishTraits& fish, std::uint64_t stream_key);
  /// noise_draws and noise_salt for a substep whose first counter is `counter` (four a substep).
  void set_noise(int draws, std::uint64_t counter);
  Kinematics get(int lane) const;
  void pad(int count);
};

}  // namespace shoal
