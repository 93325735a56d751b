#include "nearest_neighbours.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "grid_view.h"
#include "uniform_grid.h"

namespace shoal {

namespace {

// Cell side (m): the mean spacing over the bounding box, cbrt(volume / count), so a cell holds
// about one point on average and a point's nearest neighbour is mostly in its own ring of 27
// cells. A box flat along some axis counts a thousandth of its longest side there, so flat and
// linear sets of points get cells about their spacing too; coincident points share one cell.
float cell_side(const std::vector<float>& p, int count) {
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = p[a];
  for (int i = 1; i < count; ++i) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[3 * i + a]);
      hi[a] = std::max(hi[a], p[3 * i + a]);
    }
  }
  const double longest = std::max({double(hi[0]) - lo[0], double(hi[1]) - lo[1], double(hi[2]) - lo[2]});
  if (!(longest > 0.0)) return 1.0f;
  double volume = 1.0;
  for (int a = 0; a < 3; ++a) volume *= std::max(double(hi[a]) - lo[a], 1e-3 * longest);
  return float(std::cbrt(volume / count));
}

// The smallest squared distance from point i to the points at sorted positions [begin, end), in
// double, into *best2.
void scan(const double* xyz, const int* order, int i, int begin, int end, double* best2) {
  const double* p = xyz + 3 * i;
  for (int s = begin; s < end; ++s) {
    const int j = order[s];
    if (j == i) continue;
    const double* q = xyz + 3 * j;
    const double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
    const double d2 = (dx * dx + dy * dy) + dz * dz;
    *best2 = d2 < *best2 ? d2 : *best2;
  }
}

// Calls visit(begin, end) for the sorted runs of the cells along x from x0 to x1 (unwrapped cell
// coordinates) in the row (y, z): clamped to a bounded grid; cell by cell, wrapped, on a periodic
// one, at most once round.
template <class Visit>
void visit_row(const GridView& g, int x0, int x1, int y, int z, Visit&& visit) {
  if (!g.periodic) {
    if (y < 0 || y >= g.dims[1] || z < 0 || z >= g.dims[2]) return;
    x0 = std::max(x0, 0);
    x1 = std::min(x1, g.dims[0] - 1);
    if (x0 > x1) return;
    const int row = g.dims[0] * (y + g.dims[1] * z);
    visit(g.cell_start[row + x0], g.cell_start[row + x1 + 1]);
    return;
  }
  if (x1 - x0 + 1 >= g.dims[0]) x1 = x0 + g.dims[0] - 1;
  for (int x = x0; x <= x1; ++x) {
    const int c = grid_cell_index(g, x, y, z);
    visit(g.cell_start[c], g.cell_start[c + 1]);
  }
}

// The cells of ring k round cell c (unwrapped coordinates): those k cells away along the
// farthest axis. The rows on the ring's faces are whole; the others give their two ends. On a
// bounded grid only the rows inside it are looked at, so a ring costs what it holds.
template <class Visit>
void visit_ring(const GridView& g, const int c[3], int k, Visit&& visit) {
  const int z0 = g.periodic ? -k : std::max(-k, -c[2]), z1 = g.periodic ? k : std::min(k, g.dims[2] - 1 - c[2]);
  const int y0 = g.periodic ? -k : std::max(-k, -c[1]), y1 = g.periodic ? k : std::min(k, g.dims[1] - 1 - c[1]);
  for (int dz = z0; dz <= z1; ++dz) {
    for (int dy = y0; dy <= y1; ++dy) {
      const int y = c[1] + dy, z = c[2] + dz;
      if (dz == -k || dz == k || dy == -k || dy == k) {
        visit_row(g, c[0] - k, c[0] + k, y, z, visit);
      } else {
        visit_row(g, c[0] - k, c[0] - k, y, z, visit);
        visit_row(g, c[0] + k, c[0] + k, y, z, visit);
      }
    }
  }
}

// Whether rings 0 - k round cell c have visited every cell of the grid.
bool rings_cover_grid(const GridView& g, const int c[3], int k) {
  for (int a = 0; a < 3; ++a) {
    const bool covered = g.periodic ? 2 * k + 1 >= g.dims[a] : c[a] - k <= 0 && c[a] + k >= g.dims[a] - 1;
    if (!covered) return false;
  }
  return true;
}

void check_points(const double* xyz, int count) {
  if (count < 2) {
    throw std::invalid_argument("nearest-neighbour distances need at least two points, got " +
                                std::to_string(count));
  }
  for (int i = 0; i < 3 * count; ++i) {
    if (!std::isfinite(xyz[i])) {
      throw std::invalid_argument("point " + std::to_string(i / 3) + " has a coordinate that is not finite");
    }
  }
}

}  // namespace

void nearest_neighbour_distances(const double* xyz, int count, double* out) {
  check_points(xyz, count);
  // The grid is built, and queried, on the points rounded to float.
  std::vector<float> p(std::size_t(3) * count);
  double largest = 0.0;  // m, the largest |coordinate|
  for (std::size_t k = 0; k < p.size(); ++k) {
    p[k] = float(xyz[k]);
    largest = std::max(largest, std::abs(xyz[k]));
  }
  UniformGrid grid;
  grid.build(p.data(), 3, count, cell_side(p, count));
  const GridView g = grid.view();
  const double side = 1.0 / double(g.inverse_cell_size);
  // What float rounding can move a point across cell borders by (the cell coordinate is
  // computed in float from the float point, a cell coordinate at most dims + 1 from the origin
  // unless the grid is periodic, where it is the span over the side): a few float epsilons of
  // the largest coordinate and of the span in cells, far below a cell.
  double span = 0.0;
  for (int a = 0; a < 3; ++a) span = std::max(span, double(g.dims[a]) + 1.0);
  if (g.periodic) span = std::max(span, 2.0 * largest / side + 1.0);
  const double margin = 8.0 * std::numeric_limits<float>::epsilon() * (largest + span * side);
  const int* order = grid.order().data();
  for (int i = 0; i < count; ++i) {
    const int c[3] = {grid_cell_coordinate(p[3 * i], g.origin[0], g.inverse_cell_size),
                      grid_cell_coordinate(p[3 * i + 1], g.origin[1], g.inverse_cell_size),
                      grid_cell_coordinate(p[3 * i + 2], g.origin[2], g.inverse_cell_size)};
    double best2 = std::numeric_limits<double>::infinity();
    for (int k = 0;; ++k) {
      visit_ring(g, c, k, [&](int begin, int end) { scan(xyz, order, i, begin, end, &best2); });
      if (rings_cover_grid(g, c, k)) break;
      // Every point not yet visited is in ring k + 1 or beyond: at least k sides away.
      const double reach = k * side - margin;
      if (reach > 0.0 && best2 <= reach * reach) break;
    }
    out[i] = std::sqrt(best2);
  }
}

}  // namespace shoal
