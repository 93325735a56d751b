// What a fish steers by besides its school: obstacle and tank meshes, predators, and a goal.
//
// These are per-fish requests computed from the fish's own state and a few shared objects,
// outside the neighbour loop, and hard constraints applied after each substep: a fish never
// crosses a mesh triangle and never comes closer to a predator than the minimum approach
// distance, whatever the steering did.
#pragma once

#include <glm/vec3.hpp>

#include <memory>
#include <vector>

#include "coefficients.h"
#include "navigation_field.h"
#include "triangle_mesh.h"

namespace shoal {

/// A moving threat: a sphere of `radius` (m) at `position` (m) moving at `velocity` (m/s).
struct Predator {
  glm::vec3 position{0.0f};
  glm::vec3 velocity{0.0f};
  float radius = 0.0f;
};

/// A target point (one point) or a path (several) the school heads for or along.
struct Goal {
  std::vector<glm::vec3> points;  // m
  bool loop = false;               // a closed path: after the last point comes the first
  bool active() const { return !points.empty(); }
};

/// The surroundings of a school during one substep.
struct Surroundings {
  std::shared_ptr<const TriangleMesh> obstacles;  // fish stay outside
  std::shared_ptr<const TriangleMesh> container;  // fish stay inside
  std::vector<Predator> predators;
  glm::vec3 goal_direction{0.0f};  // unit, or zero: no goal force now
  float goal_reach = 0.0f;         // m, how far the school looks along it for obstacles
  const NavigationField* field = nullptr;  // the way to the goal round the meshes, if built
};

/// The fish a request is for.
struct FishView {
  glm::vec3 position;  // m
  glm::vec3 heading;   // unit
  float speed;         // m/s
  float length;        // m
  float cruise_speed;  // m/s
};

/// Push that obstacles and the tank make (m/s^2): a spring from boundary_margin in, plus
/// steering round what lies ahead within obstacle_lookahead seconds, toward the side where the
/// way is clear, or toward the side `route` (the fish's way down the navigation field, or
/// zero: none) leads to.
glm::vec3 mesh_push(const FishView& fish, const Surroundings& s, const Coefficients& c,
                    const glm::vec3& route = glm::vec3(0.0f));

/// Escape from predators (m/s^2): startle toward burst speed and turn away, splitting ahead of
/// the predator's path (the fountain effect), as hard as the fish's threat, 0 - 1 (1 at the
/// predator's surface, 0 from predator_reaction_distance out); in a fast start (a C-start,
/// kFastStartTime) as hard as at the surface. `*fast_start` (s left of the fish's fast start)
/// is set to kFastStartTime when a predator's surface comes within startle_distance of a fish
/// not in one (and escape_acceleration is not 0). The response's weight, the greatest over the
/// predators, goes to `*weight`: the fast start's acceleration budget grows with it
/// (escape_acceleration).
glm::vec3 flee(const FishView& fish, const Surroundings& s, const Coefficients& c, float* fast_start, float* weight);

/// `pull` (m/s^2: the fish's pulls toward its neighbours, the school's centre and its home)
/// without the part that would draw it toward a predator: for each predator whose surface is
/// within predator_reaction_distance, the part of the pull toward the predator's centre is
/// taken off, in proportion to twice the fish's threat (from nothing at the reaction distance
/// to all of it from half that distance in). A pull may still turn the fish along the
/// predator, never into it.
glm::vec3 short_of_predators(const FishView& fish, const Surroundings& s, const Coefficients& c, glm::vec3 pull);

/// The way toward the goal for one fish: `way` unit, or zero (no pull); `routed` if it comes
/// from the navigation field.
struct GoalWay {
  glm::vec3 way{0.0f};
  bool routed = false;
};

/// The way toward the goal for this fish. Along the school's goal direction while the fish's
/// sight line along it, as far as goal_reach, is clear: the field is coarse, the straight line
/// exact. Where the line is blocked, down the navigation field (navigation_field.h) if there is
/// one and the fish is in it; else the local rules of detour().
GoalWay goal_way(const FishView& fish, const Surroundings& s);

/// Weak turn toward `way` (unit, or zero: none), the fish's way toward the goal (m/s^2).
glm::vec3 seek_goal(const FishView& fish, const glm::vec3& way, const Coefficients& c);

/// The way toward a goal for a fish at `from` (m) heading along `heading`. If the sight line
/// along `direction` (unit) for `reach` (m) meets an obstacle, the nearest clear horizontal line
/// 15, 30 or 45 degrees to either side (at each angle the side the fish already heads to first).
/// Failing those: in a cove (the level lines to both sides blocked as well) straight back,
/// level, away from the goal, if that is clear; elsewhere along the wall, the nearest clear
/// line 60, 75 or 90 degrees to a side; else zero. Each fish finds its own way, so fish either
/// side of a rock go round their own side of it and a school splits round it; docs/model.md
/// has what each rule was measured to do in a U-shaped cove.
glm::vec3 detour(const glm::vec3& direction, const glm::vec3& from, const glm::vec3& heading, float reach,
                 const TriangleMesh* obstacles);

/// The goal direction for the school's centroid (m): toward the target, or along the path
/// toward a point goal_lookahead ahead of the nearest point of it; zero once arrived. The
/// point aimed at goes to `*target`.
glm::vec3 goal_direction(const Goal& goal, const glm::vec3& centroid, float mean_length, const Coefficients& c,
                         glm::vec3* target);

/// Whether a fish at `position` (m), of `length` (m), has a predator's surface within
/// predator_reaction_distance: the distance at which it flees, and at which it sees a threat.
bool senses_predator(const glm::vec3& position, float length, const Surroundings& s, const Coefficients& c);

/// The school's threat level after a substep of dt (s): 1 if a fish sensed a predator in it,
/// else the level before it times exp(-dt / threat_memory). So the level is
/// exp(-t / threat_memory) for the time t since a fish last sensed a predator, and 0 if none
/// ever has. It is one number for the whole school, not one per fish: startles spread from
/// fish to fish through a school (Rosenthal et al. 2015), so fish that cannot see the
/// predator react to those that can; the school here learns of it all at once, which holds
/// for the schools of a few hundred fish a bait ball is made of, less well for a very big one.
/// under_threat (coefficients.h) turns the level into the school's response; docs/model.md
/// ("Threat: bait balls") gives the derivation.
float next_threat(float threat, bool sensed, float dt, const Coefficients& c);

/// Hard constraints after a substep from `from` to `*to` (m): pushed out to the minimum
/// approach distance of each predator, and stopped short of any mesh the move would cross,
/// with the heading turned to slide along it. `step_start` is where the fish was at the start
/// of the step (the frame) this substep belongs to: the straight line from there, which is what
/// a keyframed path draws, must not cross a mesh either.
void constrain_move(const glm::vec3& step_start, const glm::vec3& from, glm::vec3* to, glm::vec3* heading,
                    float length, const Surroundings& s, const Coefficients& c);

}  // namespace shoal
