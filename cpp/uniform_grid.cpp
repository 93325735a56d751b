#include "uniform_grid.h"

#include <algorithm>
#include <limits>

namespace shoal {

namespace {

// The cell budget: about four cells a point, and never less than 16^3. A school's bounding box
// holds far fewer at the cell sizes the school uses; only points scattered much wider than
// their spacing need more, and then the grid wraps round (periodic) instead.
std::int64_t cell_budget(int count) { return std::max<std::int64_t>(4096, 4 * std::int64_t(count)); }

}  // namespace

GridView UniformGrid::view() const {
  GridView g;
  g.cell_start = cell_start_.data();
  for (int a = 0; a < 3; ++a) {
    g.dims[a] = dims_[a];
    g.origin[a] = origin_[a];
  }
  for (int a = 0; a < 3; ++a) g.inverse_cell_size[a] = inverse_cell_size_[a];
  g.periodic = periodic_ ? 1 : 0;
  return g;
}

namespace {
// Runs body(begin, end) over [0, n): over the pool's threads if there is one.
template <class Body>
void for_ranges(ThreadPool* pool, int n, int grain, Body body) {
  if (pool != nullptr) {
    pool->parallel_for(n, body, grain);
  } else if (n > 0) {
    body(0, n);
  }
}
// Points a block of the bounding box's pass.
constexpr int kBoundsBlock = 4096;
// A box [lo, hi] (m) that holds nothing, and one widened to hold the box [from_lo, from_hi].
void clear_box(float* lo, float* hi) {
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<float>::infinity();
    hi[a] = -std::numeric_limits<float>::infinity();
  }
}
void widen_box(float* lo, float* hi, const float* from_lo, const float* from_hi) {
  for (int a = 0; a < 3; ++a) {
    lo[a] = from_lo[a] < lo[a] ? from_lo[a] : lo[a];
    hi[a] = from_hi[a] > hi[a] ? from_hi[a] : hi[a];
  }
}
}  // namespace

void UniformGrid::build(const float* xyz, int stride, int count, float cell_size, int x_divisions,
                        ThreadPool* pool) {
  inverse_cell_size_[0] = float(x_divisions) / cell_size;
  inverse_cell_size_[1] = inverse_cell_size_[2] = 1.0f / cell_size;
  const std::int64_t budget = cell_budget(count);
  if (cell_start_.capacity() < std::size_t(budget) + 1) cell_start_.reserve(std::size_t(budget) + 1);

  // Bounding box, block by block and then the blocks' (a minimum is the same in any order); the
  // cell coordinate is monotone, so its cells are the extreme cells.
  const int blocks = (count + kBoundsBlock - 1) / kBoundsBlock;
  block_bounds_.resize(std::size_t(6) * blocks);
  for_ranges(pool, blocks, 1, [&](int b0, int b1) {
    for (int b = b0; b < b1; ++b) {
      float* lo = &block_bounds_[std::size_t(6) * b];
      clear_box(lo, lo + 3);
      const int end = std::min(count, (b + 1) * kBoundsBlock);
      for (int i = b * kBoundsBlock; i < end; ++i) {
        const float* p = xyz + std::size_t(stride) * i;
        widen_box(lo, lo + 3, p, p);
      }
    }
  });
  float lo[3], hi[3];
  clear_box(lo, hi);
  for (int b = 0; b < blocks; ++b) widen_box(lo, hi, &block_bounds_[6 * b], &block_bounds_[6 * b + 3]);
  double cells = 1.0;
  bool clamped = false;
  for (int a = 0; a < 3; ++a) {
    // NaN is never a bound, and with no finite coordinate there is one cell (a NaN point's
    // coordinate clamps to the low end, its cell index to the grid).
    origin_[a] = count > 0 && lo[a] <= hi[a] ? lo[a] : 0.0f;
    const std::int64_t span =
        std::max<std::int64_t>(1, std::int64_t(grid_cell_coordinate(hi[a], origin_[a], inverse_cell_size_[a])) + 1);
    dims_[a] = int(std::min<std::int64_t>(span, budget));
    clamped = clamped || span > budget;
    cells *= double(dims_[a]);
  }
  // Too wide for the budget: halve the longest side until it fits, and wrap round.
  periodic_ = clamped || cells > double(budget);
  while (double(dims_[0]) * dims_[1] * dims_[2] > double(budget)) {
    const int a = dims_[0] >= dims_[1] && dims_[0] >= dims_[2] ? 0 : (dims_[1] >= dims_[2] ? 1 : 2);
    dims_[a] = (dims_[a] + 1) / 2;
  }
  const int cell_count = dims_[0] * dims_[1] * dims_[2];

  cell_of_point_.resize(count);
  order_.resize(count);
  cell_start_.assign(std::size_t(cell_count) + 1, 0);
  const GridView g = view();
  for_ranges(pool, count, kStreamingGrain, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const float* p = xyz + std::size_t(stride) * i;
      cell_of_point_[i] = grid_cell_index(g, grid_cell_coordinate(p[0], origin_[0], inverse_cell_size_[0]),
                                          grid_cell_coordinate(p[1], origin_[1], inverse_cell_size_[1]),
                                          grid_cell_coordinate(p[2], origin_[2], inverse_cell_size_[2]));
    }
  });
  for (int i = 0; i < count; ++i) ++cell_start_[cell_of_point_[i] + 1];
  for (int c = 0; c < cell_count; ++c) cell_start_[c + 1] += cell_start_[c];
  // Scatter in increasing point index, so each cell's points stay in index order.
  // cell_start_[c] is the insertion cursor, restored afterwards.
  for (int i = 0; i < count; ++i) order_[cell_start_[cell_of_point_[i]]++] = i;
  for (int c = cell_count; c > 0; --c) cell_start_[c] = cell_start_[c - 1];
  cell_start_[0] = 0;
}

void UniformGrid::adopt_sorted_order() {
  for (std::size_t s = 0; s < order_.size(); ++s) order_[s] = int(s);
}

}  // namespace shoal
