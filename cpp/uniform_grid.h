// Uniform grid over the school, rebuilt every step by a counting sort.
//
// Cells are cubes, or shorter along x (so that a row's run overshoots a query's reach by less); the
// grid spans the points' bounding box (grid_view.h for the layout, and for the periodic fallback
// when the points are spread too wide for the cell budget). The points are counting-sorted by cell,
// x fastest, so the cells of a row along x are one contiguous run of the sorted order, and a caller
// that copies its per-point data into that order reads each neighbour row as one contiguous range.
// Within a cell the points keep their index order: the sorted order, and with it every sum over
// neighbours, depends on the positions and the order the points come in alone (the school stores
// its fish in the last sorted order, School::renumber). Memory is reserved for the largest count
// seen: rebuilding allocates nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "grid_view.h"
#include "thread_pool.h"

namespace shoal {

class UniformGrid {
 public:
  /// Sorts `count` points into cells of side `cell_size` (m) along y and z and cell_size /
  /// x_divisions along x. Point i's coordinates are xyz[stride * i + 0, 1, 2] (m).
  /// With a pool, the passes over the points that need no order (the bounding box, each
  /// point's cell) run over its threads: the same grid.
  void build(const float* xyz, int stride, int count, float cell_size, int x_divisions = 1,
             ThreadPool* pool = nullptr);

  /// Sorted position -> original point index.
  const std::vector<int>& order() const { return order_; }
  /// The caller has put its points in sorted order: point s is now the one at sorted position
  /// s, and the cells hold the same runs.
  void adopt_sorted_order();

  /// The grid as plain data for the kernels; valid until the next build.
  GridView view() const;
  /// The most cells a build of as many points as the largest seen may have: room a caller can
  /// keep per cell, so that it allocates nothing on later builds either.
  int cell_capacity() const { return cell_start_.capacity() > 0 ? int(cell_start_.capacity()) - 1 : 0; }

  /// Calls visit(begin, end) for runs of sorted positions that hold every point within
  /// `radius` (m) of p (and others, which the caller's distance test rejects), each point once.
  template <class Visit>
  void for_each_run(const float p[3], float radius, Visit&& visit) const {
    grid_for_each_run(view(), p, radius, visit);
  }

 private:
  float inverse_cell_size_[3] = {1.0f, 1.0f, 1.0f};
  int dims_[3] = {1, 1, 1};
  float origin_[3] = {0.0f, 0.0f, 0.0f};
  bool periodic_ = false;
  std::vector<int> cell_of_point_;  // per original point, while building
  std::vector<float> block_bounds_;  // per block of points, while building: lo x y z, hi x y z
  std::vector<int> cell_start_;     // cells + 1 prefix sums
  std::vector<int> order_;
};

}  // namespace shoal
