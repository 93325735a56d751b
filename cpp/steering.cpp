#include "steering.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace shoal {

void Snapshot::resize(int n) {
  for (std::vector<float>* v : {&x, &y, &z, &hx, &hy, &hz}) v->resize(n);
}

namespace {

// Sums over the neighbours within perception range.
struct Senses {
  glm::vec3 nearest_offset{0.0f};  // m, toward the nearest neighbour
  float nearest_distance2 = std::numeric_limits<float>::infinity();
  glm::vec3 personal_space{0.0f};  // sum of -r_hat * depth, depth in [0, 1]
  glm::vec3 heading_sum{0.0f};     // visible neighbours' headings
  glm::vec3 spring_sum{0.0f};      // m, visible neighbours' f(r)
  int visible = 0;
  int sensed = 0;
};

void sense_range(const SelfView& self, const Snapshot& s, int begin, int end, const Coefficients& c,
                 Senses* out) {
  const float radius = c.perception_radius * self.length;
  const float radius2 = radius * radius;
  const float optimal = c.optimal_distance * self.length;
  const float inv_side = 1.0f / (c.collision_distance * self.length);
  const float inv_reach = 1.0f / (c.fore_aft_reach * self.length);
  for (int j = begin; j < end; ++j) {
    if (j == self.sorted_index) continue;
    const glm::vec3 r(s.x[j] - self.position.x, s.y[j] - self.position.y, s.z[j] - self.position.z);
    const float d2 = glm::dot(r, r);
    if (d2 > radius2 || d2 == 0.0f) continue;
    const float d = std::sqrt(d2);
    const glm::vec3 r_hat = r / d;
    ++out->sensed;
    if (d2 < out->nearest_distance2) {
      out->nearest_distance2 = d2;
      out->nearest_offset = r;
    }
    // Personal space: the ellipsoid (along / reach)^2 + (across / side)^2 < 1 in the fish's
    // own frame. Depth 1 - e, with e that ellipsoidal distance, grows to 1 at contact.
    const float along = glm::dot(r, self.heading);
    const float across2 = std::max(d2 - along * along, 0.0f);
    const float e2 = along * along * inv_reach * inv_reach + across2 * inv_side * inv_side;
    if (e2 < 1.0f) out->personal_space -= r_hat * (1.0f - std::sqrt(e2));
    // The eyes see all but a blind sector behind; the lateral line (above) senses all round.
    if (along >= d * c.cos_half_view) {
      ++out->visible;
      out->heading_sum += glm::vec3(s.hx[j], s.hy[j], s.hz[j]);
      out->spring_sum += (d - optimal) * r_hat;
    }
  }
}

}  // namespace

glm::vec3 boundary_push(const glm::vec3& position, float length, const Coefficients& c) {
  // A spring that starts boundary_margin from the wall and grows linearly with the depth the
  // fish has gone into that margin (and beyond the wall, if it got there).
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
  return out;
}

glm::vec3 allocate(const SteeringRequests& requests, float budget) {
  const glm::vec3* ordered[4] = {&requests.collision, &requests.boundary, &requests.alignment,
                                 &requests.schooling};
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
