#include "steering.h"

#include "swim_wave.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace shoal {

void Snapshot::resize(int n) {
  for (std::vector<float>* v : {&x, &y, &z, &hx, &hy, &hz, &length, &speed}) v->resize(n);
}

namespace {

// Sums over the neighbours within perception range.
struct Senses {
  glm::vec3 nearest_offset{0.0f};  // m, toward the nearest neighbour
  float nearest_distance2 = std::numeric_limits<float>::infinity();
  glm::vec3 personal_space{0.0f};  // sum of -gap_hat * depth, depth in [0, 1]
  glm::vec3 heading_sum{0.0f};     // visible neighbours' headings
  glm::vec3 spring_sum{0.0f};      // m, visible neighbours' f(r)
  int visible = 0;
  int sensed = 0;
};

// Closest approach between two fish's straight body axes, each the segment from the snout
// (kSnoutOffset l ahead of the reference point) to the tail tip. Ericson, Real-Time Collision
// Detection (2005), 5.1.9: the closest points of the two infinite lines, clamped to the
// segments in turn. `r` is x_j - x_i. Returns the vector from the closest point on fish i's
// axis to the closest point on fish j's, and in `out_ahead` how far ahead of fish i's
// reference point its closest point lies, in body lengths (+0.3 snout, -0.7 tail tip).
// In double precision: for nearly parallel fish the closest point is ill-conditioned, and in
// single precision it would wander along the axis with rounding.
glm::vec3 axis_gap(const glm::vec3& r, const glm::vec3& heading_i, float length_i, const glm::vec3& heading_j,
                   float length_j, float* out_ahead) {
  const glm::dvec3 hi(heading_i), hj(heading_j);
  const double li = length_i, lj = length_j;
  const glm::dvec3 p1 = (kSnoutOffset * li) * hi;
  const glm::dvec3 d1 = -li * hi;
  const glm::dvec3 p2 = glm::dvec3(r) + (kSnoutOffset * lj) * hj;
  const glm::dvec3 d2 = -lj * hj;
  const glm::dvec3 w = p1 - p2;
  const double a = li * li;
  const double e = lj * lj;
  const double b = glm::dot(d1, d2);
  const double c = glm::dot(d1, w);
  const double f = glm::dot(d2, w);
  const double denom = a * e - b * b;  // >= 0; 0 when parallel
  double s = denom > 1e-12 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1.0) {
    t = 1.0;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  *out_ahead = float(kSnoutOffset - s);
  return glm::vec3((p2 + t * d2) - (p1 + s * d1));
}

// How far ahead (s) a fish anticipates a neighbour's approach: about a reaction time.
constexpr float kLookAhead = 0.25f;

void sense_range(const SelfView& self, const Snapshot& s, int begin, int end, const Coefficients& c,
                 Senses* out) {
  const float radius = c.perception_radius * self.length;
  const float radius2 = radius * radius;
  const float optimal = c.optimal_distance * self.length;
  const float personal = c.collision_distance * self.length;
  for (int j = begin; j < end; ++j) {
    if (j == self.sorted_index) continue;
    const glm::vec3 r(s.x[j] - self.position.x, s.y[j] - self.position.y, s.z[j] - self.position.z);
    const float d2 = glm::dot(r, r);
    if (d2 > radius2 || d2 == 0.0f) continue;
    const float d = std::sqrt(d2);
    const glm::vec3 r_hat = r / d;
    const glm::vec3 heading_j(s.hx[j], s.hy[j], s.hz[j]);
    ++out->sensed;
    if (d2 < out->nearest_distance2) {
      out->nearest_distance2 = d2;
      out->nearest_offset = r;
    }
    // Personal space: bodies are rods, so it is measured between the two body axes. Inside
    // collision_distance the push away grows linearly to 1 at contact.
    // The gap is taken now and kLookAhead seconds on, if both keep their velocities, whichever
    // is smaller: a fish reacts to a neighbour closing in before it arrives.
    // Where the bodies are closest now sets the push's direction and where it acts; how deep
    // it is uses the smaller of the gap now and kLookAhead seconds on, if both keep their
    // velocities: a fish reacts to a neighbour closing in before it arrives. (Taking the
    // minimum keeps the push continuous in the state, which a switch between the two would not.)
    float ahead = 0.0f;
    float ignored = 0.0f;
    const glm::vec3 gap = axis_gap(r, self.heading, self.length, heading_j, s.length[j], &ahead);
    const glm::vec3 closing = kLookAhead * (s.speed[j] * heading_j - self.speed * self.heading);
    const glm::vec3 gap_later = axis_gap(r + closing, self.heading, self.length, heading_j, s.length[j], &ignored);
    const float g_now = glm::length(gap);
    const float g = std::min(g_now, glm::length(gap_later));
    if (g < personal) {
      // Axes that touch exactly have no gap direction; push along the centres' line instead.
      const glm::vec3 away = g_now > 1e-6f * personal ? gap / g_now : r_hat;
      const glm::vec3 push = -away * (1.0f - g / personal);
      // A fish turns about its reference point, so turning away from a contact behind that
      // point would swing its tail into the neighbour. The push across the body fades out as
      // the contact moves from 0.1 L ahead of the reference point to 0.1 L behind it, leaving
      // the part along the body (speed up, slow down); the neighbour, whose front is the part
      // in contact, does the turning.
      const float along_push = glm::dot(push, self.heading);
      const float across_weight = std::clamp((ahead + 0.1f) / 0.2f, 0.0f, 1.0f);
      out->personal_space += along_push * self.heading + across_weight * (push - along_push * self.heading);
    }
    // The eyes see all but a blind sector behind; the lateral line (above) senses all round.
    const float along = glm::dot(r, self.heading);
    if (along >= d * c.cos_half_view) {
      ++out->visible;
      out->heading_sum += heading_j;
      out->spring_sum += (d - optimal) * r_hat;
    }
  }
}

}  // namespace

// The inward push is a spring that starts boundary_margin from the wall and grows linearly
// with the depth the fish has gone into that margin (and beyond the wall, if it got there).
glm::vec3 boundary_push(const glm::vec3& position, float length, const Coefficients& c) {
  const float margin = c.boundary_margin * length;
  const float k = c.boundary_strength;
  glm::vec3 push(0.0f);
  if (c.boundary == BoundaryShape::kBox) {
    for (int a = 0; a < 3; ++a) {
      const float low = position[a] - (c.boundary_center[a] - c.boundary_size[a]);
      const float high = (c.boundary_center[a] + c.boundary_size[a]) - position[a];
      if (low < margin) push[a] += k * (margin - low);
      if (high < margin) push[a] -= k * (margin - high);
    }
  } else if (c.boundary == BoundaryShape::kSphere) {
    const glm::vec3 centre(c.boundary_center[0], c.boundary_center[1], c.boundary_center[2]);
    const glm::vec3 out = position - centre;
    const float rho = glm::length(out);
    const float clearance = c.boundary_size[0] - rho;
    if (clearance < margin && rho > 0.0f) push -= (k * (margin - clearance) / rho) * out;
  }
  return push;
}

SteeringRequests steer(const SelfView& self, const Snapshot& snapshot, const SpatialHash& grid,
                       const SchoolExtent& school, const Coefficients& c) {
  Senses senses;
  const float p[3] = {self.position.x, self.position.y, self.position.z};
  grid.for_each_nearby_range(
      p, [&](int begin, int end) { sense_range(self, snapshot, begin, end, c, &senses); });

  SteeringRequests out;
  out.neighbours = senses.sensed;
  const float optimal = c.optimal_distance * self.length;
  glm::vec3 nearest_spring(0.0f);  // a1 f(r_nearest)
  if (senses.sensed > 0) {
    const float d = std::sqrt(senses.nearest_distance2);
    nearest_spring = (c.spacing * (d - optimal) / d) * senses.nearest_offset;
  }
  const bool nearest_repels = senses.sensed > 0 && senses.nearest_distance2 < optimal * optimal;

  out.collision = (c.avoidance * self.length) * senses.personal_space;
  if (nearest_repels) out.collision += nearest_spring;

  out.boundary = boundary_push(self.position, self.length, c);

  // beta d: d is the change of heading from the body axis to the best heading (the visible
  // neighbours' mean), scaled to a velocity by the fish's cruise speed.
  const float sum_length = glm::length(senses.heading_sum);
  if (senses.visible > 0 && sum_length > 1e-6f) {
    out.alignment = (c.alignment * self.cruise_speed) * (senses.heading_sum / sum_length - self.heading);
  }

  if (!nearest_repels) out.schooling += nearest_spring;
  if (senses.visible > 0) out.schooling += (c.attraction / float(senses.visible)) * senses.spring_sum;
  // g: a spring toward the school's centre that is slack inside the radius the school would
  // fill at its optimal spacing, so it gathers stragglers without squeezing the school.
  const glm::vec3 inward = school.centre - self.position;
  const float distance = glm::length(inward);
  if (distance > school.radius) {
    out.schooling += (c.centring * (distance - school.radius) / distance) * inward;
  }
  // Anchoring: a harmonic pull toward a fixed home point. Unlike g, which follows the school,
  // it holds the school's centre in place, so a school kept swimming round it mills.
  const glm::vec3 home(c.spawn_center[0], c.spawn_center[1], c.spawn_center[2]);
  out.schooling += c.anchoring * (home - self.position);
  return out;
}

glm::vec3 allocate(const SteeringRequests& requests, float budget) {
  const glm::vec3* ordered[6] = {&requests.boundary,  &requests.flee,      &requests.collision,
                                 &requests.alignment, &requests.schooling, &requests.goal};
  glm::vec3 total(0.0f);
  float left = budget;
  for (const glm::vec3* request : ordered) {
    const float magnitude = glm::length(*request);
    if (magnitude <= left) {
      total += *request;
      left -= magnitude;
    } else {
      total += (left / magnitude) * *request;
      break;
    }
  }
  return total;
}

}  // namespace shoal
