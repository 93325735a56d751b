#include "surroundings.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "motion.h"  // left_of

namespace shoal {

namespace {

// Which way to turn from a surface ahead: fans of whiskers to the left, right, up and down of
// the heading, at 15, 25, ... 85 degrees, each reaching as far ahead as the probe; the turn is
// toward the side whose whiskers clear the mesh at the smallest angle, that is toward the
// nearest edge of what is ahead (ties: the side whose first whisker runs farther, then left,
// right, up, down). A fish off to one side of an obstacle finds its own side clear first, so a
// school splits round an obstacle instead of all turning one way. Fish would rather turn than
// climb or dive: the vertical sides count as if one fan step steeper. Returns a unit vector
// across the heading.
glm::vec3 clearest_side(const TriangleMesh& mesh, const FishView& fish, float reach) {
  constexpr int kFan = 8;
  static const auto slopes = [] {  // tan(15 + 10 a degrees)
    std::array<float, kFan> t{};
    for (int a = 0; a < kFan; ++a) t[a] = float(std::tan((15.0 + 10.0 * a) * 3.14159265358979323846 / 180.0));
    return t;
  }();
  const glm::vec3 left = left_of(fish.heading);
  const glm::vec3 up = glm::cross(fish.heading, left);
  const glm::vec3 sides[4] = {left, -left, up, -up};
  int best = 0;
  float best_score = 1e9f, best_free = -1.0f;
  for (int k = 0; k < 4; ++k) {
    float score = float(kFan), first_free = 0.0f;
    for (int a = 0; a < kFan && float(a) < best_score; ++a) {
      const glm::vec3 whisker = fish.heading + slopes[a] * sides[k];
      float t = 1.0f;
      glm::vec3 n;
      const bool hit = mesh.first_hit(fish.position, fish.position + reach * whisker, &t, &n);
      if (a == 0) first_free = hit ? t : 1.0f;
      if (!hit) {
        score = float(a);
        break;
      }
    }
    if (k >= 2) score += 1.0f;
    if (score < best_score || (score == best_score && first_free > best_free)) {
      best_score = score;
      best_free = first_free;
      best = k;
    }
  }
  return sides[best];
}

// Which way to turn from a surface: toward the fish's route round it where it has one (down
// the navigation field, `route` non-zero) and the route leads off the heading by more than 15
// degrees; else toward the clearest side. The route knows which way out of a cove leads on to
// the goal, the whiskers only which edge is nearest: in the U cove a school turned by its
// whiskers milled in the cup for half a minute (the goal, weakest of the requests, gets
// nothing of the budget from a fish the walls press), one turned along its route left it.
glm::vec3 turn_side(const TriangleMesh& mesh, const FishView& fish, float reach, const glm::vec3& route) {
  const glm::vec3 across = route - glm::dot(route, fish.heading) * fish.heading;
  const float n = glm::length(across);
  if (n > 0.2588190451f) return across / n;  // sin 15 degrees
  return clearest_side(mesh, fish, reach);
}

// The spring and look-ahead of one mesh.
glm::vec3 push_from(const TriangleMesh& mesh, const FishView& fish, const Coefficients& c, const glm::vec3& route) {
  const float margin = c.boundary_margin * fish.length;
  glm::vec3 push(0.0f);
  glm::vec3 point, normal;
  // Near a surface: the same spring as the container's walls, from the margin in. The part
  // of it that brakes the fish also turns it, toward the clearest side.
  const float reach = std::max(fish.speed * c.obstacle_lookahead, margin);
  if (margin > 0.0f && mesh.closest_point(fish.position, margin, &point, &normal)) {
    const float distance = glm::length(fish.position - point);
    // A fish only closes on a surface by heading into it (it swims along its body axis): the
    // spring is weighted by how squarely it does, and lets go of a fish swimming along or
    // away from the surface, which would otherwise be held braking at a corner it is passing.
    const float approach = std::max(0.0f, -glm::dot(fish.heading, normal));
    const glm::vec3 spring = (approach * c.boundary_strength * (margin - distance)) * normal;
    push += spring;
    const float against = -glm::dot(spring, fish.heading);
    if (against > 0.0f) push += against * turn_side(mesh, fish, reach, route);
  }
  // Ahead: Reynolds' steer-to-avoid. A probe along the heading as far as the fish swims in
  // obstacle_lookahead seconds (and at least the margin); if it meets a surface, turn along
  // the surface, harder the nearer the hit, with the spring's strength at the margin.
  float t = 0.0f;
  if (reach > 0.0f && mesh.first_hit(fish.position, fish.position + reach * fish.heading, &t, &normal)) {
    push += (c.boundary_strength * margin * (1.0f - t)) * turn_side(mesh, fish, reach, route);
  }
  return push;
}

}  // namespace

glm::vec3 mesh_push(const FishView& fish, const Surroundings& s, const Coefficients& c, const glm::vec3& route) {
  glm::vec3 push(0.0f);
  if (s.obstacles) push += push_from(*s.obstacles, fish, c, route);
  if (s.container) push += push_from(*s.container, fish, c, route);
  return push;
}

namespace {

// Whether a predator's surface is within `reach` (m) of the point.
bool predator_within(const glm::vec3& position, float reach, const Surroundings& s) {
  for (const Predator& p : s.predators) {
    if (glm::length(position - p.position) - p.radius < reach) return true;
  }
  return false;
}

// A fish's threat from one predator, 0 - 1: from 0 at the reaction distance (m, from the
// predator's surface) linearly to 1 at its surface; `distance` (m) is from its centre.
float threat_from(float distance, const Predator& p, float reaction) {
  return std::clamp(1.0f - (distance - p.radius) / reaction, 0.0f, 1.0f);
}

}  // namespace

glm::vec3 flee(const FishView& fish, const Surroundings& s, const Coefficients& c, float* fast_start, float* weight) {
  glm::vec3 total(0.0f);
  *weight = 0.0f;
  const float reaction = c.predator_reaction_distance * fish.length;
  const float startle = c.startle_distance * fish.length;
  // The C-start is all or none (Eaton et al. 1977): the Mauthner cells fire, or they do not.
  // A fish fires when a predator comes within startle_distance, and fires again only once its
  // fast start is over.
  if (*fast_start <= 0.0f && c.escape_acceleration > 0.0f && predator_within(fish.position, startle, s)) {
    *fast_start = kFastStartTime;
  }
  const bool starting = *fast_start > 0.0f;
  const float turn_rate = starting ? std::max(c.flee_rate, c.fast_turn_rate) : c.flee_rate;  // 1/s
  const float reach = starting ? std::max(reaction, startle) : reaction;
  for (const Predator& p : s.predators) {
    const glm::vec3 away = fish.position - p.position;
    const float distance = glm::length(away);
    // A fish in its fast start responds to every predator within reach as if at its surface.
    const float threat = threat_from(distance, p, reaction);
    const float w = starting && distance - p.radius < reach ? 1.0f : threat;
    if (w <= 0.0f || distance <= 0.0f) continue;
    *weight = std::max(*weight, w);
    // Escape heading. Away from the predator; a fish ahead of the predator's path flees mostly
    // sideways, out of the path (the fountain effect, Hall et al. 1986): the part of `away`
    // along the predator's motion is weighted down to a third, so the school splits ahead of
    // the predator, flows round its flanks and can rejoin behind it.
    glm::vec3 escape = away / distance;
    const float predator_speed = glm::length(p.velocity);
    if (predator_speed > 1e-6f) {
      const glm::vec3 path = p.velocity / predator_speed;
      const float ahead = glm::dot(away, path);
      if (ahead > 0.0f) {
        const glm::vec3 side = away - ahead * path;
        const glm::vec3 bent = side + (ahead / 3.0f) * path;
        if (glm::length(bent) > 1e-6f) escape = glm::normalize(bent);
      }
    }
    // Startle: propulsion raised so that speed heads for burst speed, U' = gamma (U_burst -
    // U_cruise) more along the heading at full threat, which holds a fish at burst speed
    // against its drag; and a stroke (Domenici & Blake 1997: an escape reaches its top speed
    // within about 0.1 s, at 40 - 250 m/s^2, hundreds of body lengths a second squared),
    // escape_acceleration at cruise speed, falling linearly to nothing at the top speed it
    // strokes for (below), so that speed rises to it on the time scale (U_top - U_cruise) /
    // a_escape (0.035 s by default in a fast start). A C-start turns the body first and strokes after (Domenici & Blake:
    // stage 1, the turn, then stage 2, the push): the fast start is weighted by how far the
    // fish already heads along its escape, cos of the angle between them, none while it still
    // faces the threat side. All the fish near a predator that strikes dart off at once, each
    // away from it: the flash expansion (Pitcher & Parrish 1993). The turn toward the escape
    // heading is at flee_rate, as the head-axis term turns toward the best heading; in a fast
    // start at c.fast_turn_rate (kFastStartTurnRate), which the locomotion lets it
    // (motion_kernel_impl.h).
    // The fast start strokes toward max_speed, the graded flight toward burst speed: an escape
    // peaks at 13 - 19 L/s within a tenth of a second and averages about 10 L/s (Videler &
    // Wardle 1991; Harper & Blake 1990), so the peak is the C-start's, and once it is over
    // the speed relaxes toward burst speed on the drag's time, 1 / drag.
    const glm::vec3 turn = (turn_rate * std::max(fish.speed, fish.cruise_speed)) * (escape - fish.heading);
    const float top = starting ? std::max(c.max_speed, c.burst_speed) : c.burst_speed;  // L/s
    float stroke = 0.0f;  // L/s^2, the fast start's
    if (top > c.cruise_speed) {
      const float shortfall = std::max(0.0f, top * fish.length - fish.speed) / ((top - c.cruise_speed) * fish.length);
      const float facing = std::max(0.0f, glm::dot(fish.heading, escape));
      stroke = c.escape_acceleration * std::min(shortfall, 1.0f) * facing;
    }
    const glm::vec3 push =
        (c.drag * (c.burst_speed - c.cruise_speed) * fish.length + stroke * fish.length) * fish.heading;
    total += w * (turn + push);
  }
  return total;
}

// Why: the school's pulls point at its centre and its home, and a predator that has gone into
// the school, or over its home, sits there. Under threat those pulls are ten times as strong in
// a bait ball (threat_cohesion), so they pressed the fish nearest the predator against its
// min_approach shell, which then carried them along sideways at the predator's speed (with a
// predator 10 L across swimming through a bait ball of 100 fish at 4.8 L/s, 20 % of the
// fish-frames after the first second moved more than 60 degrees off their heading; 3 % with
// the pull toward the predator taken off, tests/test_surroundings.py). Fish keep clear of a
// predator and regroup round it, not through it (Pitcher & Wyche 1983: the vacuole).
glm::vec3 short_of_predators(const FishView& fish, const Surroundings& s, const Coefficients& c, glm::vec3 pull) {
  const float reaction = c.predator_reaction_distance * fish.length;
  for (const Predator& p : s.predators) {
    const glm::vec3 toward = p.position - fish.position;
    const float distance = glm::length(toward);
    if (distance <= 0.0f || reaction <= 0.0f) continue;
    const float threat = threat_from(distance, p, reaction);
    const glm::vec3 u = toward / distance;
    const float in = glm::dot(pull, u);
    if (in > 0.0f) pull -= (std::min(1.0f, 2.0f * threat) * in) * u;
  }
  return pull;
}

bool senses_predator(const glm::vec3& position, float length, const Surroundings& s, const Coefficients& c) {
  return predator_within(position, c.predator_reaction_distance * length, s);
}

float next_threat(float threat, bool sensed, float dt, const Coefficients& c) {
  return sensed ? 1.0f : threat * std::exp(-dt / c.threat_memory);
}

GoalWay goal_way(const FishView& fish, const Surroundings& s) {
  if (s.field != nullptr) {
    if (s.field->clear(fish.position, fish.position + s.goal_reach * s.goal_direction)) return {s.goal_direction, false};
    const glm::vec3 down = s.field->downhill(fish.position);
    if (glm::dot(down, down) > 0.0f) return {down, true};
  }
  return {detour(s.goal_direction, fish.position, fish.heading, s.goal_reach, s.obstacles.get()), false};
}

glm::vec3 seek_goal(const FishView& fish, const glm::vec3& way, const Coefficients& c) {
  if (glm::dot(way, way) == 0.0f) return glm::vec3(0.0f);
  return (c.goal_strength * fish.cruise_speed) * (way - fish.heading);
}

glm::vec3 detour(const glm::vec3& direction, const glm::vec3& from, const glm::vec3& heading, float reach,
                 const TriangleMesh* obstacles) {
  if (obstacles == nullptr || glm::dot(direction, direction) == 0.0f) return direction;
  float t = 0.0f;
  glm::vec3 normal;
  const auto clear = [&](const glm::vec3& way) { return !obstacles->first_hit(from, from + reach * way, &t, &normal); };
  if (clear(direction)) return direction;
  // The side the fish already heads to, of the goal's direction, first (left on a tie).
  const float first = direction.x * heading.y - direction.y * heading.x >= 0.0f ? 1.0f : -1.0f;
  const auto turned = [&](int k, float turn) {  // k * 15 degrees to the side `turn`, about the vertical
    const float angle = float(k) * 0.2617993877991494f;
    const float cosine = std::cos(angle), sine = turn * std::sin(angle);
    return glm::vec3(cosine * direction.x - sine * direction.y, sine * direction.x + cosine * direction.y, direction.z);
  };
  for (int k = 1; k <= 3; ++k) {
    for (const float turn : {first, -first}) {
      if (clear(turned(k, turn))) return turned(k, turn);
    }
  }
  // Walls ahead and on both sides, level: a cove. Back out the way it came.
  const glm::vec3 level_back(-direction.x, -direction.y, 0.0f);
  const float n = glm::length(level_back);
  if (!(n > 1e-6f)) return glm::vec3(0.0f);
  const glm::vec3 back = level_back / n, side(-back.y, back.x, 0.0f);
  const bool cove = !clear(side) && !clear(-side);
  if (cove) return clear(back) ? back : glm::vec3(0.0f);
  // A wall with open water along it: along the wall, the fish's own side first.
  for (int k = 4; k <= 6; ++k) {
    for (const float turn : {first, -first}) {
      if (clear(turned(k, turn))) return turned(k, turn);
    }
  }
  return glm::vec3(0.0f);
}

glm::vec3 goal_direction(const Goal& goal, const glm::vec3& centroid, float mean_length, const Coefficients& c,
                         glm::vec3* target_out) {
  if (!goal.active()) return glm::vec3(0.0f);
  const float arrive = c.goal_radius * mean_length;
  const std::vector<glm::vec3>& pts = goal.points;
  glm::vec3 target = pts[0];
  if (pts.size() > 1) {
    // The nearest point of the path to the centroid, as arc length along it.
    const int segments = int(pts.size()) - (goal.loop ? 0 : 1);
    float best2 = -1.0f, best_arc = 0.0f, arc = 0.0f, total = 0.0f;
    std::vector<float> starts(segments);
    for (int k = 0; k < segments; ++k) {
      const glm::vec3 a = pts[k], b = pts[(k + 1) % pts.size()];
      const glm::vec3 ab = b - a;
      const float len2 = glm::dot(ab, ab);
      const float u = len2 > 0.0f ? std::clamp(glm::dot(centroid - a, ab) / len2, 0.0f, 1.0f) : 0.0f;
      const glm::vec3 q = a + u * ab;
      const float d2 = glm::dot(centroid - q, centroid - q);
      starts[k] = arc;
      if (best2 < 0.0f || d2 < best2) {
        best2 = d2;
        best_arc = arc + u * std::sqrt(len2);
      }
      arc += std::sqrt(len2);
    }
    total = arc;
    // The carrot: goal_lookahead body lengths further along (wrapping round a loop).
    float want = best_arc + c.goal_lookahead * mean_length;
    if (goal.loop && total > 0.0f) want = std::fmod(want, total);
    if (!goal.loop && want >= total) {
      target = pts.back();
    } else {
      int k = int(std::upper_bound(starts.begin(), starts.end(), want) - starts.begin()) - 1;
      k = std::clamp(k, 0, segments - 1);
      const glm::vec3 a = pts[k], b = pts[(k + 1) % pts.size()];
      const float len = glm::length(b - a);
      target = len > 0.0f ? a + ((want - starts[k]) / len) * (b - a) : a;
      *target_out = target;
      if (goal.loop) return glm::length(target - centroid) > 1e-6f ? glm::normalize(target - centroid) : glm::vec3(0.0f);
    }
  }
  *target_out = target;
  const glm::vec3 to = target - centroid;
  const float d = glm::length(to);
  return d > arrive ? to / d : glm::vec3(0.0f);
}

namespace {

void slide_along(const glm::vec3& normal, glm::vec3* heading) {
  const float into = glm::dot(*heading, normal);
  if (into < 0.0f) {
    const glm::vec3 slid = *heading - into * normal;
    *heading = glm::length(slid) > 1e-3f ? glm::normalize(slid) : normal;
  }
}

// The first crossing of the segment a-b with the obstacles or the tank: its parameter along
// the segment and the surface's normal facing a.
bool first_mesh_hit(const Surroundings& s, const glm::vec3& a, const glm::vec3& b, float* t, glm::vec3* normal) {
  bool hit = false;
  for (const TriangleMesh* mesh : {s.obstacles.get(), s.container.get()}) {
    float tm = 0.0f;
    glm::vec3 nm;
    if (mesh != nullptr && mesh->first_hit(a, b, &tm, &nm) && (!hit || tm < *t)) {
      hit = true;
      *t = tm;
      *normal = nm;
    }
  }
  return hit;
}

}  // namespace

void constrain_move(const glm::vec3& step_start, const glm::vec3& from, glm::vec3* to, glm::vec3* heading,
                    float length, const Surroundings& s, const Coefficients& c) {
  // Predators: out to the minimum approach distance from the predator's surface, heading
  // turned so it no longer points in.
  for (const Predator& p : s.predators) {
    const float keep = p.radius + c.min_approach * length;
    const glm::vec3 out = *to - p.position;
    const float d = glm::length(out);
    if (d >= keep) continue;
    const glm::vec3 n = d > 1e-6f ? out / d : -*heading;
    *to = p.position + keep * n;
    const float inward = glm::dot(*heading, n);
    if (inward < 0.0f) {
      const glm::vec3 slid = *heading - inward * n;
      *heading = glm::length(slid) > 1e-6f ? glm::normalize(slid) : n;
    }
  }
  // Meshes: never cross a triangle. A move that would is cut short where it comes within
  // `clearance` of the surface, measured along the surface's normal (so that grazing moves do
  // not creep ever closer), and what is left of it slides along the surface, if the slide
  // itself is clear (collide and slide). The heading turns to slide along the surface too. A
  // fish pressed against a wall by its steering so moves along the wall instead of stalling.
  const float clearance = 0.02f * length;
  float t = 0.0f;
  glm::vec3 normal;
  if (first_mesh_hit(s, from, *to, &t, &normal)) {
    const glm::vec3 move = *to - from;
    const float distance = glm::length(move);
    const float closing = std::max(-glm::dot(move, normal) / distance, 1e-6f);  // cosine
    const float allowed = std::max(t * distance - clearance / closing, 0.0f);
    const glm::vec3 cut = from + (allowed / distance) * move;
    glm::vec3 rest = *to - cut;
    rest -= glm::dot(rest, normal) * normal;
    float t2 = 0.0f;
    glm::vec3 n2;
    *to = first_mesh_hit(s, cut, cut + rest, &t2, &n2) ? cut : cut + rest;
    slide_along(normal, heading);
  }
  // The frame's chord. The substeps' own moves can each be clear while the straight line from
  // the frame's start to a point past a corner cuts it. By induction the chord to `from` is
  // clear (it is the previous substep's end, or the start itself), so a move whose chord
  // crosses is cancelled.
  if (step_start != from && first_mesh_hit(s, step_start, *to, &t, &normal)) {
    *to = from;
    slide_along(normal, heading);
  }
}

}  // namespace shoal
