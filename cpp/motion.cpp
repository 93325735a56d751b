#include "motion.h"

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include <algorithm>
#include <cmath>

namespace shoal {

namespace {

constexpr float kTwoPi = 6.283185307179586f;

// Below this speed (body lengths a second) a fish turns as if it swam this fast: it can still
// turn on the spot, but no faster than the turn-radius limit allows at this speed.
constexpr float kTurningSpeedFloor = 0.05f;

// Unit vector to the fish's left, horizontal, for a heading that is not vertical (the pitch
// limit keeps it so).
glm::vec3 left_of(const glm::vec3& heading) {
  const glm::vec3 left(-heading.y, heading.x, 0.0f);  // z_hat x heading
  const float n = glm::length(left);
  return n > 1e-6f ? left / n : glm::vec3(0.0f, 1.0f, 0.0f);
}

// Keeps the heading's climb angle within the pitch limit, keeping its compass direction.
glm::vec3 limit_pitch(const glm::vec3& heading, const glm::vec3& fallback, float sin_max_pitch) {
  if (std::fabs(heading.z) <= sin_max_pitch) return heading;
  glm::vec3 horizontal(heading.x, heading.y, 0.0f);
  float h = glm::length(horizontal);
  if (h < 1e-6f) {
    horizontal = glm::vec3(fallback.x, fallback.y, 0.0f);
    h = glm::length(horizontal);
  }
  const float cos_max = std::sqrt(1.0f - sin_max_pitch * sin_max_pitch);
  return glm::vec3(horizontal * (cos_max / h)) + glm::vec3(0.0f, 0.0f, std::copysign(sin_max_pitch, heading.z));
}

// Signed turn (rad) from one heading to the next about the vertical, positive to the left.
float yaw_angle(const glm::vec3& from, const glm::vec3& to) {
  const float cross_z = from.x * to.y - from.y * to.x;
  const float dot_h = from.x * to.x + from.y * to.y;
  return std::atan2(cross_z, dot_h);
}

}  // namespace

float tail_beat_frequency(float speed, const FishTraits& fish, const Coefficients& c) {
  const float f = speed / (fish.swimming_number * fish.length);
  return std::min(std::max(f, c.min_frequency), c.max_frequency);
}

Kinematics integrate(const Kinematics& now, const FishTraits& fish, const glm::vec3& steering,
                     float noise_left, float noise_up, float dt, float smoothing,
                     const Coefficients& c) {
  const float l = fish.length;
  Kinematics next;

  // Speed. Along the heading the equation of motion is U' = alpha - gamma U + a_t, with the
  // propulsion alpha = gamma U_cruise so that a lone fish settles at its cruise speed. Drag is
  // taken implicitly, U1 = (U + dt (alpha + a_t)) / (1 + gamma dt): stable for any dt.
  const float along = glm::dot(steering, now.heading);
  const float alpha = c.drag * c.cruise_speed * l;
  const float speed = (now.speed + dt * (alpha + along)) / (1.0f + c.drag * dt);
  next.speed = std::min(std::max(speed, c.min_speed * l), c.max_speed * l);
  // A fish cannot swim backwards. The braking that would take it below its slowest speed is
  // unmet, as an acceleration (solving the speed update for a_t): it turns the fish instead,
  // so a fish asked to go back the way it came turns round rather than stalling against a wall.
  const float unmet = std::max(0.0f, (c.min_speed * l - speed) * (1.0f + c.drag * dt) / dt);

  // Heading. Across the heading, the steering and a random drift turn the body axis: a normal
  // acceleration a_n turns a body moving at U at omega = |a_n| / U. The drift is rotational
  // diffusion, an angle of standard deviation wander sqrt(dt) a step (a third as much in the
  // vertical: fish hold their depth), written as the acceleration that turns by that angle.
  const glm::vec3 left = left_of(now.heading);
  const glm::vec3 up = glm::cross(now.heading, left);
  // The turn is taken at the new speed, the speed the fish covers its path with this step, so
  // that the radius limit holds for the path actually swept.
  const float turning_speed = std::max(next.speed, kTurningSpeedFloor * l);
  const float drift = c.wander * turning_speed / std::sqrt(dt);
  glm::vec3 lateral = steering - along * now.heading;
  // A fish turns round by yawing, not by looping over the top, and it commits to a side: the
  // one the request leans to when the turn begins (dead astern: left), kept until it need not
  // turn round any more, so that a request flickering from side to side cannot stall it.
  next.turning_round = 0.0f;
  if (unmet > 0.0f) {
    next.turning_round = now.turning_round != 0.0f ? now.turning_round
                                                   : (glm::dot(lateral, left) >= 0.0f ? 1.0f : -1.0f);
    lateral += (next.turning_round * unmet) * left;
  }
  const glm::vec3 normal = lateral + drift * (noise_left * left + (noise_up / 3.0f) * up);
  const float normal_magnitude = glm::length(normal);
  // The turn rate is capped twice: by the muscles (max_turn_rate), and by the tightest
  // routine turn radius R, omega <= U / R.
  const float max_rate = std::min(c.max_turn_rate, turning_speed / (c.min_turn_radius * l));
  const float turn = std::min(normal_magnitude / turning_speed, max_rate) * dt;
  glm::vec3 heading = now.heading;
  if (normal_magnitude > 0.0f && turn > 0.0f) {
    heading = std::cos(turn) * now.heading + std::sin(turn) * (normal / normal_magnitude);
  }
  heading = glm::normalize(limit_pitch(glm::normalize(heading), now.heading, c.sin_max_pitch));
  next.heading = heading;

  // The yaw rate that drives bank and bend, low-pass filtered so they do not flicker.
  const float yaw_rate = yaw_angle(now.heading, heading) / dt;
  next.yaw_rate = now.yaw_rate + smoothing * (yaw_rate - now.yaw_rate);

  // Semi-implicit Euler: the new velocity moves the fish.
  next.position = now.position + (dt * next.speed) * heading;

  // The wave's phase is integrated, phi += 2 pi f dt, so the body never jumps when f changes.
  const float phase = now.phase + kTwoPi * tail_beat_frequency(next.speed, fish, c) * dt;
  next.phase = phase - kTwoPi * std::floor(phase / kTwoPi);
  return next;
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
