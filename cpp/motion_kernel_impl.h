// Locomotion in bulk: a block of fish advanced by one substep, eight at a time, written once
// against the SIMD pack interface and compiled once per path (see neighbour_kernel_impl.h).
// Internal linkage throughout.
//
// Every lane does the IEEE operations the one-fish formulas below spell out, in their order,
// with both sides of each choice computed and one selected; the elementary functions are
// simd_math_impl.h's, float operations only: a school steps to the same bits on either path.
#pragma once

#include <algorithm>
#include <cmath>

#include "coefficients.h"
#include "motion_block.h"
#include "simd_math_impl.h"

namespace shoal {
namespace {

// The F8 packs' std::floor, for |x| < 2^31: truncation, one less where that rounded up.
inline F8 floor_pack(F8 x) {
  const F8 t = truncate(x);
  return t - select(x < t, splat(1.0f), splat(0.0f));
}

// (a.b) as glm::dot sums a vec3's products: (x + y) + z.
inline F8 dot3(F8 ax, F8 ay, F8 az, F8 bx, F8 by, F8 bz) { return (ax * bx + ay * by) + az * bz; }

// The unit vector to a fish's left, horizontal, z_hat x heading normalised; (0, 1, 0) for a
// heading too near vertical to have one (the pitch limit keeps headings off it).
inline void left_of(F8 hx, F8 hy, F8* x, F8* y, F8* z) {
  const F8 zero = splat(0.0f);
  const F8 n = sqrt((hy * hy + hx * hx) + zero * zero);
  const M8 has_left = n > splat(1e-6f);
  *x = select(has_left, (-hy) / n, zero);
  *y = select(has_left, hx / n, splat(1.0f));
  *z = select(has_left, zero / n, zero);
}

// The random turn over one step of h = dt (integrate_pack): its rate at the step's end,
// w1 = keep w0 + kick n1, and its mean over the step, the rate the heading turns at,
// carry w0 + coupled n1 + own n2 (n1, n2 independent standard normals).
//
// With tau = wander_time the rate is an Ornstein-Uhlenbeck process of stationary standard
// deviation s, dw = -w / tau dt + s sqrt(2 / tau) dW. Given w0, w1 and the turn over the step,
// Theta = int_0^h w dt, are jointly normal (Gillespie 1996, exact updating of the OU process and
// its integral); with x = h / tau and a = exp(-x):
//   E w1 = a w0,                 Var w1 = s^2 (1 - a^2),
//   E Theta = tau (1 - a) w0,    Var Theta = s^2 tau^2 (2x - 3 + 4a - a^2),
//   Cov(w1, Theta) = s^2 tau (1 - a)^2.
// The mean rate is Theta / h; its part along n1 is Cov / sd(w1), the rest of its variance is
// its own. Taking the turn as the mean rate, not the end rate, keeps the heading's statistics
// exact for any step, and lets tau go to 0 smoothly: the mean then has variance 2 s^2 tau / h =
// wander^2 / h, the white noise of wander_time 0 (keep 0, the mean rate the end rate).
// s = wander / sqrt(2 tau), so that over times long against tau the heading diffuses as
// wander^2 a second, Var Theta -> 2 s^2 tau T, as the white noise does. Computed in double with
// expm1: at x = 1e-5 the variances are differences of terms 1e5 times larger than themselves.
struct WanderStep {
  float keep, kick;            // 1; rad/s
  float carry, coupled, own;   // 1; rad/s; rad/s
};
inline WanderStep wander_step(float dt_s, const Coefficients& c) {
  if (c.wander_time <= 0.0f) {
    const float kick = c.wander / std::sqrt(dt_s);
    return {0.0f, kick, 0.0f, kick, 0.0f};
  }
  const double x = double(dt_s) / c.wander_time;
  const double s = c.wander / std::sqrt(2.0 * c.wander_time);  // rad/s
  const double e = std::expm1(-x);                              // a - 1
  const double end_variance = -e * (2.0 + e);                    // Var w1 / s^2 = 1 - a^2
  const double mean_variance = (2.0 * (x + e) - e * e) / (x * x);  // Var(Theta / h) / s^2
  const double coupled = e * e / x / std::sqrt(end_variance);    // Cov(w1, Theta / h) / sd(w1) / s
  const double own = std::sqrt(std::max(0.0, mean_variance - coupled * coupled));
  return {float(1.0 + e), float(s * std::sqrt(end_variance)), float(-e / x), float(s * coupled), float(s * own)};
}

// The random turn's uniform numbers for lanes [at, at + 8) (motion_block.h): per draw, two
// floats of 24 bits from two consecutive counters of each fish's stream (random.h), u1 in
// (0, 1], whose logarithm is finite, and u2 in [0, 1), each exact (a 24-bit integer times
// 2^-24, and one minus it). A pair not drawn is u1 = 1, u2 = 0, for which Box-Muller's
// radius is 0: no noise. Drawn here, eight fish at a time, the same bits as random.h's mixer
// a fish at a time, which the school ran before the kernel: its four 64-bit mixes a fish took
// 2.9 % of a step's time (measured by doing them twice). 10,000 fish, one thread pinned, in
// turns (2026-12-21, 20 runs each): 0.966x the step time (median), 0.951x (least); 2,528 ->
// 2,448 instructions a fish-step on the AVX2 path (bench/instructions.py).
inline void wander_uniforms(const MotionBlock& b, int at, F8 u[4]) {
  const F8 one = splat(1.0f), scale = splat(0x1.0p-24f);
  for (int d = 0; d < 2; ++d) {
    const bool drawn = d < b.noise_draws;
    u[2 * d] = drawn ? one - bits24_lanes(b.wander_key + at, b.noise_salt[2 * d]) * scale : one;
    u[2 * d + 1] = drawn ? bits24_lanes(b.wander_key + at, b.noise_salt[2 * d + 1]) * scale : splat(0.0f);
  }
}

// Two standard normal numbers from two uniform ones (Box-Muller): r cos(2 pi u2) and
// r sin(2 pi u2), r = sqrt(-2 ln u1); the second a third as large (the vertical: fish hold
// their depth).
inline void wander_normals(F8 u1, F8 u2, F8* left, F8* up) {
  const F8 r = sqrt(splat(-2.0f) * log_pack(u1));
  F8 sin_noise, cos_noise;
  sin_cos(splat(kTwoPi) * u2, &sin_noise, &cos_noise);
  *left = r * cos_noise;
  *up = (r * sin_noise) / splat(3.0f);
}

// Eight fish: the block's lanes [at, at + 8).
inline void integrate_pack(MotionBlock& b, int at, float dt_s, float smoothing_s, const WanderStep& w,
                           const Coefficients& c) {
  const F8 zero = splat(0.0f), one = splat(1.0f);
  const F8 dt = splat(dt_s), smoothing = splat(smoothing_s);
  const F8 drag = splat(c.drag);
  const F8 l = load(b.length + at);
  const F8 hx = load(b.heading[0] + at), hy = load(b.heading[1] + at), hz = load(b.heading[2] + at);
  const F8 sx = load(b.steering[0] + at), sy = load(b.steering[1] + at), sz = load(b.steering[2] + at);
  const F8 now_speed = load(b.speed + at);

  // Speed. Along the heading the equation of motion is U' = alpha - gamma U + a_t, with the
  // propulsion alpha = gamma U_cruise so that a lone fish settles at its cruise speed. Drag is
  // taken implicitly, U1 = (U + dt (alpha + a_t)) / (1 + gamma dt): stable for any dt.
  const F8 along = dot3(sx, sy, sz, hx, hy, hz);
  const F8 alpha = splat(c.drag * c.cruise_speed) * l;
  const F8 damping = one + drag * dt;
  const F8 raw_speed = (now_speed + dt * (alpha + along)) / damping;
  const F8 slowest = splat(c.min_speed) * l;
  const F8 speed = min(max(raw_speed, slowest), splat(c.max_speed) * l);
  // A fish cannot swim backwards. The braking that would take it below its slowest speed is
  // unmet, as an acceleration (solving the speed update for a_t): it turns the fish instead,
  // so a fish asked to go back the way it came turns round rather than stalling against a wall.
  const F8 unmet = max(zero, ((slowest - raw_speed) * damping) / dt);

  // Heading. Across the heading, the steering and a random turn turn the body axis: a normal
  // acceleration a_n turns a body moving at U at omega = |a_n| / U. up = heading x left.
  F8 left_x, left_y, left_z;
  left_of(hx, hy, &left_x, &left_y, &left_z);
  const F8 up_x = hy * left_z - left_y * hz;
  const F8 up_y = hz * left_x - left_z * hx;
  const F8 up_z = hx * left_y - left_x * hy;
  // The turn is taken at the new speed, the speed the fish covers its path with this step, so
  // that the radius limit holds for the path actually swept.
  const F8 turning_speed = max(speed, splat(kTurningSpeedFloor) * l);
  F8 lat_x = sx - along * hx, lat_y = sy - along * hy, lat_z = sz - along * hz;
  // A fish turns round by yawing, not by looping over the top, and it commits to a side: the
  // one the request leans to when the turn begins (dead astern: left), kept until it need not
  // turn round any more, so that a request flickering from side to side cannot stall it.
  const M8 braking = unmet > zero;
  const F8 now_round = load(b.turning_round + at);
  const F8 side = select(dot3(lat_x, lat_y, lat_z, left_x, left_y, left_z) >= zero, one, -one);
  const F8 round = select(braking, select(now_round != zero, now_round, side), zero);
  const F8 round_push = round * unmet;
  lat_x = select(braking, lat_x + round_push * left_x, lat_x);
  lat_y = select(braking, lat_y + round_push * left_y, lat_y);
  lat_z = select(braking, lat_z + round_push * left_z, lat_z);
  // The random turn, as the rate it turns the fish at (rad/s), left and up. A fish's
  // spontaneous turns last a while: the rate is an Ornstein-Uhlenbeck process, the persistent
  // turning walker Gautrais et al. (2009) found fish to follow (wander_step above).
  F8 u[4];
  wander_uniforms(b, at, u);
  F8 n1_left, n1_up, n2_left = zero, n2_up = zero;
  wander_normals(u[0], u[1], &n1_left, &n1_up);
  if (w.own != 0.0f) wander_normals(u[2], u[3], &n2_left, &n2_up);
  const F8 was_left = load(b.wander_rate[0] + at), was_up = load(b.wander_rate[1] + at);
  store(b.wander_rate[0] + at, splat(w.keep) * was_left + splat(w.kick) * n1_left);
  store(b.wander_rate[1] + at, splat(w.keep) * was_up + splat(w.kick) * n1_up);
  const F8 turn_left = splat(w.carry) * was_left + splat(w.coupled) * n1_left + splat(w.own) * n2_left;
  const F8 turn_up = splat(w.carry) * was_up + splat(w.coupled) * n1_up + splat(w.own) * n2_up;
  const F8 nx = lat_x + turning_speed * (turn_left * left_x + turn_up * up_x);
  const F8 ny = lat_y + turning_speed * (turn_left * left_y + turn_up * up_y);
  const F8 nz = lat_z + turning_speed * (turn_left * left_z + turn_up * up_z);
  const F8 normal_magnitude = sqrt(dot3(nx, ny, nz, nx, ny, nz));
  // The turn rate is capped twice: by the muscles (max_turn_rate), and by the tightest
  // routine turn radius R, omega <= U / R; in a fast start by kFastStartTurnRate alone (a
  // C-start turns the body nearly on the spot, no routine turn).
  const F8 fast_start = load(b.fast_start + at);
  const M8 starting = fast_start > zero;
  const F8 routine_rate = min(splat(c.max_turn_rate), turning_speed / (splat(c.min_turn_radius) * l));
  const F8 max_rate = select(starting, splat(kFastStartTurnRate), routine_rate);
  const F8 turn = min(normal_magnitude / turning_speed, max_rate) * dt;
  const M8 turns = (normal_magnitude > zero) & (turn > zero);
  F8 sin_turn, cos_turn;
  sin_cos(turn, &sin_turn, &cos_turn);
  F8 tx = select(turns, cos_turn * hx + sin_turn * (nx / normal_magnitude), hx);
  F8 ty = select(turns, cos_turn * hy + sin_turn * (ny / normal_magnitude), hy);
  F8 tz = select(turns, cos_turn * hz + sin_turn * (nz / normal_magnitude), hz);
  // glm::normalize: v times 1 / sqrt(v.v).
  F8 inverse = one / sqrt(dot3(tx, ty, tz, tx, ty, tz));
  tx = tx * inverse, ty = ty * inverse, tz = tz * inverse;
  // The climb angle within the pitch limit, keeping the compass direction (or the one before,
  // for a heading straight up or down).
  const F8 sin_max = splat(c.sin_max_pitch);
  const M8 too_steep = sin_max < select(tz < zero, -tz, tz);
  F8 flat_x = tx, flat_y = ty;
  F8 flat_n = sqrt((tx * tx + ty * ty) + zero * zero);
  const M8 vertical = flat_n < splat(1e-6f);
  flat_x = select(vertical, hx, flat_x);
  flat_y = select(vertical, hy, flat_y);
  flat_n = select(vertical, sqrt((hx * hx + hy * hy) + zero * zero), flat_n);
  const F8 flat_scale = splat(std::sqrt(1.0f - c.sin_max_pitch * c.sin_max_pitch)) / flat_n;
  tx = select(too_steep, flat_x * flat_scale + zero, tx);
  ty = select(too_steep, flat_y * flat_scale + zero, ty);
  tz = select(too_steep, zero * flat_scale + select(tz < zero, -sin_max, sin_max), tz);
  inverse = one / sqrt(dot3(tx, ty, tz, tx, ty, tz));
  tx = tx * inverse, ty = ty * inverse, tz = tz * inverse;

  // The yaw rate that drives bank and bend, low-pass filtered so they do not flicker: the
  // signed turn about the vertical, positive to the left, over dt. In a fast start it is taken
  // as it is: the C-start bends the body into its C within the turn, about 20 ms (Eaton et al.
  // 1977), where the filter would take turn_smoothing; once the fast start is over, the bend
  // relaxes from there through the filter.
  const F8 cross_z = hx * ty - hy * tx;
  const F8 dot_h = hx * tx + hy * ty;
  const F8 yaw_rate = atan2_pack(cross_z, dot_h) / dt;
  const F8 now_yaw_rate = load(b.yaw_rate + at);
  store(b.yaw_rate + at, select(starting, yaw_rate, now_yaw_rate + smoothing * (yaw_rate - now_yaw_rate)));

  // Semi-implicit Euler: the new velocity moves the fish. The separation from bodies closer
  // than the least clearance (neighbour_kernel.h) moves it sideways out of them, its part
  // across the new heading only: the fish's progress along its path, and so the radius of the
  // path it sweeps, are what locomotion set.
  const F8 stride = dt * speed;
  F8 ex = load(b.separation[0] + at), ey = load(b.separation[1] + at), ez = load(b.separation[2] + at);
  // A pair's move is half its shortfall, and the clearance is at most the collision distance,
  // so no one contact moves a fish more than half that. Summed over many, as in fish stacked
  // at one point by set_state or a scatter spawn far too small for the school, the moves
  // flung fish metres in one substep (1,000 fish in a micrometre: 19 m). The sum is kept to
  // that bound: such a stack comes apart over a few substeps, and a school whose contacts are
  // a few hundredths of a length deep, as any school swimming is, never meets it.
  const F8 most = splat(0.5f * c.collision_distance) * l;
  const F8 e2 = dot3(ex, ey, ez, ex, ey, ez);
  const M8 over = e2 > most * most;
  const F8 cut = select(over, most / sqrt(select(over, e2, one)), one);
  ex = ex * cut, ey = ey * cut, ez = ez * cut;
  const F8 forward = dot3(ex, ey, ez, tx, ty, tz);
  ex = ex - forward * tx, ey = ey - forward * ty, ez = ez - forward * tz;
  store(b.position[0] + at, (load(b.position[0] + at) + stride * tx) + ex);
  store(b.position[1] + at, (load(b.position[1] + at) + stride * ty) + ey);
  store(b.position[2] + at, (load(b.position[2] + at) + stride * tz) + ez);

  // The wave's phase is integrated, phi += 2 pi f dt, so the body never jumps when f changes;
  // f from Nagai's swimming number (tail_beat_frequency, motion.h).
  const F8 two_pi = splat(kTwoPi);
  const F8 frequency = min(max(speed / (load(b.swimming_number + at) * l), splat(c.min_frequency)), splat(c.max_frequency));
  const F8 phase = load(b.phase + at) + (two_pi * frequency) * dt;
  store(b.phase + at, phase - two_pi * floor_pack(phase / two_pi));
  store(b.heading[0] + at, tx);
  store(b.heading[1] + at, ty);
  store(b.heading[2] + at, tz);
  store(b.speed + at, speed);
  store(b.turning_round + at, round);
  store(b.fast_start + at, max(fast_start - dt, zero));
}

// The block's state from `count` fish's, consecutive in memory, kStateFloats floats a fish
// (Kinematics, motion.h), and back: eight fish at a time as two sets of eight 8-float records,
// floats 0 - 7 and 5 - 12, through gather_records' transpose; the rest fish by fish. (Value by
// value, the state's 13 floats back out of the block alone took 2.3 % of a step's time,
// measured by doing it twice. Eight at a time: 2,421 -> 2,375 instructions a fish-step at
// 10,000 fish; with the sums written in place (neighbour_kernel.h), one thread pinned, in
// turns, 0.959x the step time (median of 16 runs), 0.987x (least); 2026-12-21.)
constexpr int kStateFloats = MotionBlock::kStateFloats;
constexpr int kStateTail = kStateFloats - 8;  // the first of the last eight floats
inline void state_offsets(int offset[8]) {
  for (int l = 0; l < 8; ++l) offset[l] = l * kStateFloats * int(sizeof(float));
}
void load_state_impl(MotionBlock* block, int count, const float* state) {
  alignas(32) int offset[8];
  state_offsets(offset);
  float* const out = block->state();
  int at = 0;
  for (; at + 8 <= count; at += 8) {
    const char* const first = reinterpret_cast<const char*>(state + at * kStateFloats);
    F8 head[8], tail[8];
    gather_records(first, offset, head);
    gather_records(first + kStateTail * sizeof(float), offset, tail);
    for (int f = 0; f < 8; ++f) store(out + f * MotionBlock::kLanes + at, head[f]);
    for (int f = 8; f < kStateFloats; ++f) store(out + f * MotionBlock::kLanes + at, tail[f - kStateTail]);
  }
  for (; at < count; ++at) {
    for (int f = 0; f < kStateFloats; ++f) out[f * MotionBlock::kLanes + at] = state[at * kStateFloats + f];
  }
}
void store_state_impl(const MotionBlock* block, int count, float* state) {
  alignas(32) int offset[8];
  state_offsets(offset);
  const float* const in = block->state();
  int at = 0;
  for (; at + 8 <= count; at += 8) {
    char* const first = reinterpret_cast<char*>(state + at * kStateFloats);
    F8 head[8], tail[8];
    for (int f = 0; f < 8; ++f) head[f] = load(in + f * MotionBlock::kLanes + at);
    for (int f = kStateTail; f < kStateFloats; ++f) tail[f - kStateTail] = load(in + f * MotionBlock::kLanes + at);
    scatter_records(first + kStateTail * sizeof(float), offset, tail);
    scatter_records(first, offset, head);  // floats kStateTail - 7 again, the same values
  }
  for (; at < count; ++at) {
    for (int f = 0; f < kStateFloats; ++f) state[at * kStateFloats + f] = in[f * MotionBlock::kLanes + at];
  }
}

void integrate_impl(MotionBlock* block, int count, float dt, float smoothing, const Coefficients& c) {
  const WanderStep w = wander_step(dt, c);
  for (int at = 0; at < count; at += 8) integrate_pack(*block, at, dt, smoothing, w, c);
}

}  // namespace
}  // namespace shoal
