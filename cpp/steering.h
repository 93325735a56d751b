// What a fish senses of its neighbours and the steering it asks for.
//
// The seed's equation of motion, per unit mass,
//   x'' = -gamma x' + alpha n + beta d + a1 f(r_nearest) + sum_j a2 f(r_j) + g,
// is split in two. Drag (-gamma x') and propulsion (alpha n, along the body axis) are
// locomotion: they set the speed and are always applied (motion.h). The other terms steer, and
// they are grouped into Reynolds' three rules, each an acceleration request, between the
// surroundings' requests (surroundings.h):
//   1. walls, obstacles and the tank (a wall is harder than a neighbour: it comes first, as
//      obstacle avoidance does in Reynolds 1999);
//   2. fleeing predators;
//   3. collision avoidance: push apart two bodies whose axes come within collision_distance
//      (bodies are rods, so the gap is measured between the axes), and the nearest-neighbour
//      spring a1 f(r_nearest) while it repels (closer than the optimal distance); bodies
//      closer than the least clearance (two upright bodies' reach, neighbour_kernel.h) are
//      also moved apart outright;
//   4. velocity matching: the head-axis term beta d, turning toward the best heading;
//   5. flock centring: the nearest-neighbour spring while it attracts, the schooling term
//      a2 f averaged over the visible neighbours (an average, not the seed's plain sum, so that
//      the school's stiffness does not grow with its density), and the centring force g;
//   6. the goal, weakest of all.
// Reynolds' prioritised allocation then takes the requests in that order, each whole while the
// acceleration budget lasts, the first that does not fit scaled to what is left, the rest
// dropped: when a collision threatens, schooling waits.
//
// f(r) = (|r| - D) r / |r| is the pair force of the seed's terms four and five: repulsive
// inside the optimal distance D, attractive outside it, zero at D.
#pragma once

#include <glm/vec3.hpp>

#include <vector>

#include "coefficients.h"
#include "neighbour_kernel.h"
#include "uniform_grid.h"

namespace shoal {

/// Fish positions, headings and lengths gathered in the grid's sorted order, padded by
/// kSnapshotPadding, read by every fish's neighbour loop in a step: positions as struct of
/// arrays for the scan of the grid rows, and everything as one 32-byte record a fish
/// (neighbour_kernel.h, kRecord...) for the neighbours found, which are read one fish at a time.
struct Snapshot {
  std::vector<float> x, y, z;  // m
  std::vector<float> record;   // kRecordFloats a fish
  void resize(int n);
};

/// The steering requests of one fish (m/s^2); the allocation takes them in the order boundary,
/// flee, collision, alignment, schooling, goal.
struct SteeringRequests {
  glm::vec3 collision{0.0f};
  glm::vec3 boundary{0.0f};   // walls, obstacles, the tank (surroundings.h)
  glm::vec3 flee{0.0f};       // predators (surroundings.h)
  glm::vec3 alignment{0.0f};
  glm::vec3 schooling{0.0f};
  glm::vec3 goal{0.0f};       // weakest: it never breaks the school apart (surroundings.h)
  int neighbours = 0;  // fish within perception range, all directions
};

/// Where the school is: its centroid and the radius it would fill at its optimal spacing (m).
struct SchoolExtent {
  glm::vec3 centre{0.0f};
  float radius = 0.0f;
};

/// The neighbour kernel's view of `snapshot` on `grid` (and `lists`, if any) with the
/// coefficients it senses by: one place that maps Coefficients onto NeighbourData.
NeighbourData neighbour_data(const Snapshot& snapshot, const UniformGrid& grid, const Coefficients& c,
                             const NeighbourListView& lists = NeighbourListView());

/// What the fish in sorted slots [begin, end), at most kSenseStride of them, sense of their
/// neighbours, into a motion block (MotionBlock::senses: lanes [0, end - begin)): through the
/// SIMD neighbour kernel (neighbour_kernel.h, simd_path.h), from each fish's Verlet list if
/// `lists` has some (neighbour_lists.h), else from the grid.
void sense_neighbours(const Snapshot& snapshot, const UniformGrid& grid, const Coefficients& c, int begin, int end,
                      float* out, const NeighbourListView& lists = NeighbourListView());

}  // namespace shoal
