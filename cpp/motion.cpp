#include "motion.h"

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "neighbour_kernel.h"
#include "random.h"

namespace shoal {

glm::vec3 left_of(const glm::vec3& heading) {
  const glm::vec3 left(-heading.y, heading.x, 0.0f);  // z_hat x heading
  const float n = glm::length(left);
  return n > 1e-6f ? left / n : glm::vec3(0.0f, 1.0f, 0.0f);
}

float tail_beat_frequency(float speed, const FishTraits& fish, const Coefficients& c) {
  const float f = speed / (fish.swimming_number * fish.length);
  return std::min(std::max(f, c.min_frequency), c.max_frequency);
}

// The neighbour kernel writes field f of lane k at senses()[f * kSenseStride + k]
// (neighbour_kernel.h): the block's arrays of sums must lie in SenseField's order, kLanes apart.
static_assert(MotionBlock::kLanes == kSenseStride, "a block's lanes are the kernel's stride");
#define SHOAL_SENSE_AT(member, field)                                                                      \
  static_assert(offsetof(MotionBlock, member) == offsetof(MotionBlock, nearest_offset) +                  \
                                                     sizeof(float) * kSenseStride * (field),                \
                "MotionBlock::" #member " is not where SenseField puts it")
SHOAL_SENSE_AT(nearest_distance2, kNearestDistance2);
SHOAL_SENSE_AT(personal_space, kPersonalX);
SHOAL_SENSE_AT(separation, kSeparationX);
SHOAL_SENSE_AT(heading_sum, kHeadingSumX);
SHOAL_SENSE_AT(spring_sum, kSpringSumX);
SHOAL_SENSE_AT(visible, kVisible);
SHOAL_SENSE_AT(sensed, kSensed);
#undef SHOAL_SENSE_AT

// Kernels::load_state and store_state copy a fish's Kinematics as kStateFloats floats into the
// block's state arrays, which lie in the same order, kLanes apart.
static_assert(sizeof(Kinematics) == MotionBlock::kStateFloats * sizeof(float) && offsetof(Kinematics, position) == 0 &&
                  offsetof(Kinematics, heading) == 3 * sizeof(float) && offsetof(Kinematics, speed) == 6 * sizeof(float) &&
                  offsetof(Kinematics, phase) == 7 * sizeof(float) && offsetof(Kinematics, yaw_rate) == 8 * sizeof(float) &&
                  offsetof(Kinematics, turning_round) == 9 * sizeof(float) &&
                  offsetof(Kinematics, fast_start) == 10 * sizeof(float) &&
                  offsetof(Kinematics, wander_left) == 11 * sizeof(float) &&
                  offsetof(Kinematics, wander_up) == 12 * sizeof(float),
              "Kinematics is kStateFloats floats in the block's order");
#define SHOAL_STATE_AT(member, field)                                                                      \
  static_assert(offsetof(MotionBlock, member) == sizeof(float) * MotionBlock::kLanes * (field),              \
                "MotionBlock::" #member " is not where the state's floats put it")
SHOAL_STATE_AT(position, 0);
SHOAL_STATE_AT(heading, 3);
SHOAL_STATE_AT(speed, 6);
SHOAL_STATE_AT(phase, 7);
SHOAL_STATE_AT(yaw_rate, 8);
SHOAL_STATE_AT(turning_round, 9);
SHOAL_STATE_AT(fast_start, 10);
SHOAL_STATE_AT(wander_rate, 11);
#undef SHOAL_STATE_AT

void MotionBlock::set_state(int lane, const Kinematics& now) {
  for (int a = 0; a < 3; ++a) {
    position[a][lane] = now.position[a];
    heading[a][lane] = now.heading[a];
  }
  speed[lane] = now.speed;
  phase[lane] = now.phase;
  yaw_rate[lane] = now.yaw_rate;
  turning_round[lane] = now.turning_round;
  fast_start[lane] = now.fast_start;
  wander_rate[0][lane] = now.wander_left;
  wander_rate[1][lane] = now.wander_up;
}

void MotionBlock::set_fish(int lane, const FishTraits& fish, std::uint64_t stream_key) {
  length[lane] = fish.length;
  swimming_number[lane] = fish.swimming_number;
  escape_budget[lane] = 0.0f;
  wander_key[lane] = stream_key;
}

void MotionBlock::set_noise(int draws, std::uint64_t counter) {
  noise_draws = draws;
  for (int k = 0; k < 4; ++k) noise_salt[k] = (counter + std::uint64_t(k)) * kCounterSpread;
}

Kinematics MotionBlock::get(int lane) const {
  Kinematics k;
  for (int a = 0; a < 3; ++a) {
    k.position[a] = position[a][lane];
    k.heading[a] = heading[a][lane];
  }
  k.speed = speed[lane];
  k.phase = phase[lane];
  k.yaw_rate = yaw_rate[lane];
  k.turning_round = turning_round[lane];
  k.fast_start = fast_start[lane];
  k.wander_left = wander_rate[0][lane];
  k.wander_up = wander_rate[1][lane];
  return k;
}

void MotionBlock::pad(int count) {
  const int end = (count + 7) / 8 * 8;
  for (float* field : {&position[0][0], &position[1][0], &position[2][0], &heading[0][0], &heading[1][0],
                       &heading[2][0], speed, phase, yaw_rate, turning_round, fast_start, &wander_rate[0][0],
                       &wander_rate[1][0], length, swimming_number,
                       &nearest_offset[0][0], &nearest_offset[1][0], &nearest_offset[2][0], nearest_distance2,
                       &personal_space[0][0], &personal_space[1][0], &personal_space[2][0], &separation[0][0],
                       &separation[1][0], &separation[2][0], &heading_sum[0][0],
                       &heading_sum[1][0], &heading_sum[2][0], &spring_sum[0][0], &spring_sum[1][0],
                       &spring_sum[2][0], visible, sensed, centring_slack, escape_budget}) {
    for (int lane = count; lane < end; ++lane) field[lane] = field[0];
  }
  for (int lane = count; lane < end; ++lane) wander_key[lane] = wander_key[0];
}

glm::quat body_orientation(const glm::vec3& heading, float yaw_rate, const Coefficients& c) {
  const glm::vec3 forward = heading;
  const glm::vec3 left = left_of(heading);
  const glm::vec3 up = glm::cross(forward, left);
  const glm::quat frame = glm::quat_cast(glm::mat3(forward, left, up));
  // Bank: the dorsal side tilts toward the centre of the turn. A positive roll about the
  // forward axis tilts it to the right, and a left turn has a positive yaw rate.
  const float bank = std::min(std::max(-c.bank_gain * yaw_rate, -c.max_bank), c.max_bank);
  const glm::quat roll = glm::angleAxis(bank, glm::vec3(1.0f, 0.0f, 0.0f));
  return glm::normalize(frame * roll);
}

WaveDrive wave_drive(const Kinematics& state, const FishTraits& fish, const Coefficients& c) {
  const auto fractions = bone_length_fractions();
  const float l = fish.length;

  // Bainbridge: the tail's amplitude grows with speed and saturates at cruise. Half of it at
  // rest, all of it from cruise speed up.
  const float relative_speed = state.speed / (c.cruise_speed * l);
  const float scale = std::min(1.0f, 0.5f + 0.5f * relative_speed);

  // Bend into a turn. A body lying along a path of curvature kappa = yaw_rate / U turns by
  // kappa times the arc length between the midpoints of two bones at their joint (bone 0: from
  // the snout to its midpoint). Concave toward the turn: a left turn (positive yaw rate)
  // swings the rear to the left, a negative angle. The total is capped at max_bend.
  const float turning_speed = std::max(state.speed, kTurningSpeedFloor * l);
  const float curvature = state.yaw_rate / turning_speed;  // 1/m
  float gain = -c.turn_bend * curvature * l;
  float total_arc = 0.0f;
  for (int k = 0; k < kBoneCount; ++k) total_arc += 0.5f * float(fractions[k] + (k ? fractions[k - 1] : 0.0));
  if (std::fabs(gain) * total_arc > c.max_bend) gain = std::copysign(c.max_bend / total_arc, gain);
  return {scale, gain};
}

}  // namespace shoal
