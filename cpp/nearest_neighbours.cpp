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
// about one point on average and a point's nearest neighbour is mostly found by the first walk,
// within one cell width. A box flat along some axis counts a thousandth of its longest side there, so flat and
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
  const double side = 1.0 / double(g.inverse_cell_size[0]);  // cubes
  // The walk is exact for the float points; the distances are the double ones, which differ
  // from those by a few float epsilons of the largest coordinate at most.
  const double margin = 4.0 * std::numeric_limits<float>::epsilon() * largest;
  const int* order = grid.order().data();
  for (int i = 0; i < count; ++i) {
    double best2 = std::numeric_limits<double>::infinity();
    for (double radius = side;; radius *= 2.0) {
      grid_for_each_run(g, &p[3 * i], float(radius), [&](int begin, int end) { scan(xyz, order, i, begin, end, &best2); });
      // Every point not visited is farther than the radius.
      const double reach = radius - margin;
      if (reach > 0.0 && best2 <= reach * reach) break;
    }
    out[i] = std::sqrt(best2);
  }
}

}  // namespace shoal
