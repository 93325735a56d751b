// A navigation field for goals: the length of the shortest way to the target from every cell of
// a coarse lattice over the scene, round the obstacles and inside the tank, so that a fish whose
// sight line to the target is blocked can head down it instead of guessing by local rules.
//
// The lattice. Cubic cells of side h (about a body length) over a box holding the meshes, the
// target and the school, plus a margin. A cell is blocked when a mesh comes within the
// clearance h sqrt(3) / 2 (1 + 1e-3) of its centre, a little more than half the cell's
// diagonal. That is what makes the lattice's edges safe: two free cells are joined only if they
// touch (the 26 neighbours, centres at most h sqrt(3) apart), and every point of the segment
// between their centres lies within h sqrt(3) / 2 of one end or the other, so closer to that
// end than the mesh is: no edge between free cells crosses a triangle, however thin the wall.
// Cells are blocked inside thick obstacles only near their surface; the cells deeper in are free
// but cannot be reached from outside (no edge crosses the blocked shell), and the same holds
// for everything outside a tank: the sweep from a target in open water never gets there. So
// "outside the container" needs no inside-test of its own.
//
// The sweep. Dijkstra over the free cells with the 26-neighbourhood, from seeds round the
// target (the free cells within 2 h + the clearance of it that see it in a straight line, each
// starting at its own distance to the target). Why Dijkstra and not fast marching: it is exact
// for the graph it walks (the tests check it against a closed form and a brute force), it is
// simple and deterministic (ties broken by cell index), and the field only has to point the
// right way round an obstacle, not measure the way to the centimetre. In open water a cell
// offset (a, b, c) from a seed, a >= b >= c, is h (sqrt(3) c + sqrt(2) (b - c) + (a - b)) away:
// diagonal steps while all three offsets last, then face diagonals, then straight ones. That
// overestimates the straight line by at most 12.8 % (offsets 1 : 0.41 : 0.32; 8.2 % in a
// plane), and fish do not follow the lattice's edges anyway: they aim at the farthest cell down
// the way that they can see (downhill()), so only which way round an obstacle is shorter can
// come out wrong, and only for two ways within some 13 % of each other.
//
// The metric. A fish can climb or dive no steeper than max_pitch, so the shortest way it can
// swim between two points d apart, dz of that vertical, is max(|d|, |dz| / sin max_pitch): at
// least |d|, and at least what it takes to rise |dz| at the steepest pitch (a zigzag or a
// spiral reaches exactly that). Each edge costs that much, so the field prefers a way round an
// obstacle to a way over it, as fish do, unless the way round is much longer. With max_pitch
// 0 no edge may climb (a level school).
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "triangle_mesh.h"

namespace shoal {

class NavigationField {
 public:
  /// At most this many cells: a bigger box gets bigger cells.
  static constexpr int kMaxCells = 1 << 18;

  /// Lays the lattice over [lo, hi] (m) with cells of side `cell` (m, > 0; grown until the
  /// lattice has at most kMaxCells) and marks the cells blocked by either mesh (either may be
  /// null). Forgets any sweep.
  void lay_out(const glm::vec3& lo, const glm::vec3& hi, float cell, std::shared_ptr<const TriangleMesh> obstacles,
               std::shared_ptr<const TriangleMesh> container);

  /// The distance to `target` (m) from every free cell, for fish that climb at most
  /// `max_pitch` (rad, 0 - pi/2). False, and no field, if no free cell near the target sees it.
  bool sweep(const glm::vec3& target, float max_pitch);

  bool laid_out() const { return !blocked_.empty(); }
  bool swept() const { return swept_; }
  /// Whether p lies in the lattice, at least `cells` cells from its faces.
  bool covers(const glm::vec3& p, float cells = 0.0f) const;
  const glm::vec3& target() const { return target_; }
  float cell_size() const { return cell_; }
  const int* dims() const { return dims_; }
  const glm::vec3& origin() const { return lo_; }  // the lattice's low corner (m)
  /// Cell centre (m) of lattice index (i, j, k).
  glm::vec3 centre(int i, int j, int k) const;
  bool blocked(int i, int j, int k) const { return blocked_[index(i, j, k)] != 0; }
  /// The swept distance (m) of the cell holding p; infinity if p is outside the lattice, in a
  /// blocked cell or one the sweep did not reach.
  float distance(const glm::vec3& p) const;
  float cell_distance(int i, int j, int k) const { return distance_[index(i, j, k)]; }

  /// The way toward the target for a fish at p (m): the unit vector from p to the farthest
  /// point down the field (up to 8 cells on, or the target itself) that p sees in a straight
  /// line. Zero if p is outside the lattice or nothing near it is reached. Reads only.
  glm::vec3 downhill(const glm::vec3& p) const;

  /// Whether the segment a -> b crosses neither mesh.
  bool clear(const glm::vec3& a, const glm::vec3& b) const;

 private:
  int index(int i, int j, int k) const { return (k * dims_[1] + j) * dims_[0] + i; }
  // The lattice index of the cell holding p, which the lattice covers.
  void cell_of(const glm::vec3& p, int ijk[3]) const;
  float edge_cost(const glm::vec3& d) const;
  void seed(const glm::vec3& target);
  // The reached cell next to p with the shortest way on through it, that p sees; -1 if none.
  int entry_cell(const glm::vec3& p) const;

  std::shared_ptr<const TriangleMesh> obstacles_, container_;
  glm::vec3 lo_{0.0f};
  float cell_ = 0.0f;
  int dims_[3] = {0, 0, 0};
  float clearance_ = 0.0f;
  std::vector<std::uint8_t> blocked_;
  std::vector<float> distance_;               // m, infinity where not reached
  std::vector<std::int32_t> next_;            // the neighbour one step nearer the target; -1 at a seed
  std::vector<std::pair<float, int>> heap_;   // the sweep's frontier, kept between sweeps
  glm::vec3 target_{0.0f};
  float inverse_sin_pitch_ = 1.0f;            // 0: no climbing at all
  bool swept_ = false;
};

}  // namespace shoal
