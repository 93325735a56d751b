// The steering of a block of fish, eight at a time, written once against the SIMD pack
// interface and compiled once per path (see neighbour_kernel_impl.h): the requests of the
// school (steering.h has the model: the seed's equation of motion grouped into Reynolds' rules)
// and their prioritised allocation. Internal linkage throughout.
//
// Each lane does the IEEE operations of the one-fish formulas, in their order; a term a fish
// does not have is not added at all (adding +0 could turn a -0 into +0), so the bits do not
// depend on which lanes a fish shares a pack with.
#pragma once

#include "coefficients.h"
#include "motion_block.h"
#include "motion_kernel_impl.h"  // dot3, left_of

namespace shoal {
namespace {

struct V3 {
  F8 x, y, z;
};
inline V3 load3(const float (*a)[MotionBlock::kLanes], int at) { return {load(a[0] + at), load(a[1] + at), load(a[2] + at)}; }
inline void store3(float (*a)[MotionBlock::kLanes], int at, const V3& v) {
  store(a[0] + at, v.x);
  store(a[1] + at, v.y);
  store(a[2] + at, v.z);
}
inline V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(F8 k, const V3& v) { return {k * v.x, k * v.y, k * v.z}; }
inline V3 operator/(const V3& v, F8 k) { return {v.x / k, v.y / k, v.z / k}; }
inline F8 dot(const V3& a, const V3& b) { return dot3(a.x, a.y, a.z, b.x, b.y, b.z); }
inline F8 length(const V3& v) { return sqrt(dot(v, v)); }
inline V3 select(M8 m, const V3& a, const V3& b) { return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)}; }
inline V3 splat3(const float v[3]) { return {splat(v[0]), splat(v[1]), splat(v[2])}; }

// The walls of the boundary box or sphere: a spring that starts boundary_margin from the wall
// and grows linearly with the depth the fish has gone into that margin (and beyond the wall,
// if it got there).
inline V3 boundary_push(const V3& p, F8 l, const Coefficients& c) {
  const F8 zero = splat(0.0f);
  const F8 margin = splat(c.boundary_margin) * l;
  const F8 k = splat(c.boundary_strength);
  V3 push{zero, zero, zero};
  if (c.boundary == BoundaryShape::kBox) {
    F8* axis[3] = {&push.x, &push.y, &push.z};
    const F8 position[3] = {p.x, p.y, p.z};
    for (int a = 0; a < 3; ++a) {
      const F8 low = position[a] - splat(c.boundary_center[a] - c.boundary_size[a]);
      const F8 high = splat(c.boundary_center[a] + c.boundary_size[a]) - position[a];
      *axis[a] = select(low < margin, *axis[a] + k * (margin - low), *axis[a]);
      *axis[a] = select(high < margin, *axis[a] - k * (margin - high), *axis[a]);
    }
  } else if (c.boundary == BoundaryShape::kSphere) {
    const V3 out = p - splat3(c.boundary_center);
    const F8 rho = length(out);
    const F8 clearance = splat(c.boundary_size[0]) - rho;
    const M8 pressed = (clearance < margin) & (rho > zero);
    push = select(pressed, push - ((k * (margin - clearance)) / rho) * out, push);
  }
  return push;
}

// The part of `push` that opposes `heading` turned into a push across it, toward the side the
// push leans to: a push straight against the heading would only brake a fish, never turn it.
// Head-on, it turns left (any side will do, but always the same one, for determinism).
inline V3 turn_instead_of_brake(const V3& push, const V3& h) {
  const F8 zero = splat(0.0f);
  const F8 against = -dot(push, h);
  const M8 brakes = against > zero;
  const V3 across = push + against * h;  // the push without its along-heading part
  const F8 n = length(across);
  // left_of(heading) + (0, 0, 1e-3), normalised as glm::normalize does: v (1 / sqrt(v.v)).
  V3 left;
  left_of(h.x, h.y, &left.x, &left.y, &left.z);
  left = left + V3{zero, zero, splat(1e-3f)};
  const V3 side = (splat(1.0f) / length(left)) * left;
  const V3 unit = select(n > splat(1e-6f) * against, across / n, side);
  return select(brakes, push + against * unit, push);
}

// Eight fish: the block's lanes [at, at + 8).
inline void steer_pack(MotionBlock& b, int at, const Coefficients& c) {
  const F8 zero = splat(0.0f);
  const V3 p = load3(b.position, at), h = load3(b.heading, at);
  const F8 l = load(b.length + at);
  const F8 sensed = load(b.sensed + at), visible = load(b.visible + at);
  const F8 nearest_d2 = load(b.nearest_distance2 + at);
  const F8 optimal = splat(c.optimal_distance) * l;
  // a1 f(r_nearest), f(r) = (|r| - D) r / |r|.
  const M8 has_nearest = sensed > zero;
  const F8 d = sqrt(nearest_d2);
  const V3 nearest_spring = ((splat(c.spacing) * (d - optimal)) / d) * load3(b.nearest_offset, at);
  const M8 repels = has_nearest & (nearest_d2 < optimal * optimal);
  const M8 attracts = and_not(has_nearest, repels);

  // Collision avoidance: the personal-space pushes, and the nearest-neighbour spring while it
  // repels.
  V3 collision = (splat(c.avoidance) * l) * load3(b.personal_space, at);
  collision = select(repels, collision + nearest_spring, collision);
  store3(b.request[MotionBlock::kCollision], at, collision);

  store3(b.request[MotionBlock::kBoundary], at, turn_instead_of_brake(boundary_push(p, l, c), h));

  // beta d: d is the change of heading from the body axis to the best heading (the visible
  // neighbours' mean), scaled to a velocity by the fish's cruise speed.
  const V3 heading_sum = load3(b.heading_sum, at);
  const F8 sum_length = length(heading_sum);
  const M8 aligns = (visible > zero) & (sum_length > splat(1e-6f));
  const V3 none{zero, zero, zero};
  const V3 alignment = (splat(c.alignment) * (splat(c.cruise_speed) * l)) * (heading_sum / sum_length - h);
  store3(b.request[MotionBlock::kAlignment], at, select(aligns, alignment, none));

  // Flock centring: the nearest-neighbour spring while it attracts, the schooling term a2 f
  // averaged over the visible neighbours, and g, a spring toward the school's centre that is
  // slack inside the radius the school would fill at its optimal spacing, so it gathers
  // stragglers without squeezing the school.
  V3 schooling = select(attracts, none + nearest_spring, none);
  schooling = select(visible > zero, schooling + (splat(c.attraction) / visible) * load3(b.spring_sum, at), schooling);
  const V3 inward = splat3(b.centre) - p;
  const F8 distance = length(inward);
  const F8 slack = load(b.centring_slack + at);
  schooling = select(distance > slack, schooling + ((splat(c.centring) * (distance - slack)) / distance) * inward,
                     schooling);
  // Anchoring: a harmonic pull toward a fixed home point. Unlike g, which follows the school,
  // it holds the school's centre in place, so a school kept swimming round it mills.
  schooling = schooling + splat(c.anchoring) * (splat3(c.spawn_center) - p);
  store3(b.request[MotionBlock::kSchooling], at, schooling);
  store3(b.request[MotionBlock::kFlee], at, none);
  store3(b.request[MotionBlock::kGoal], at, none);
}

void steer_impl(MotionBlock* block, int count, const Coefficients& c) {
  for (int at = 0; at < count; at += 8) steer_pack(*block, at, c);
}

// Reynolds' prioritised allocation: the requests in order, each whole while the budget lasts,
// the first that does not fit scaled to what is left, the rest dropped. The budget is
// (max_acceleration + escape_budget) l, but the escape budget is the flee request's alone: what
// of it the flee request has not used is taken off before the requests after it, which so
// get no more than max_acceleration allows (a fleeing fish does not school harder).
void allocate_impl(MotionBlock* block, int count, float max_acceleration) {
  MotionBlock& b = *block;
  const F8 zero = splat(0.0f);
  for (int at = 0; at < count; at += 8) {
    V3 total{zero, zero, zero};
    const F8 l = load(b.length + at);
    const F8 escape = load(b.escape_budget + at) * l;
    F8 left = (splat(max_acceleration) + load(b.escape_budget + at)) * l;
    M8 done = zero < zero;  // no lane yet
    for (int r = 0; r < MotionBlock::kRequests; ++r) {
      const V3 request = load3(b.request[r], at);
      const F8 magnitude = length(request);
      const M8 fits = and_not(magnitude <= left, done);
      const M8 cut = and_not(and_not(zero <= zero, fits), done);  // neither done nor fitting
      total = select(fits, total + request, select(cut, total + (left / magnitude) * request, total));
      left = select(fits, left - magnitude, left);
      done = done | cut;
      if (r == MotionBlock::kFlee) {
        const F8 unused = max(zero, escape - select(fits, magnitude, zero));
        left = select(escape > zero, max(zero, left - unused), left);
      }
    }
    store3(b.steering, at, total);
  }
}

}  // namespace
}  // namespace shoal
