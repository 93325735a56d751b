// Each point's distance to its nearest other point, exactly, in about O(N): the metric behind
// the school's nearest-neighbour distance (python/shoal/metrics.py), which a bake takes at every
// frame.
//
// The points go into a uniform grid (uniform_grid.h) of cells about as wide as the mean spacing
// over their bounding box. Each point's search visits the rings of cells round its own, ring k
// being the cells k cells away in the farthest axis; every point in ring k + 1 or beyond is at
// least k cell widths away (the point lies inside its own cell), so the search stops after ring
// k once the nearest found is no farther than that (less a margin well above float rounding),
// or once the rings have covered the whole grid.
#pragma once

namespace shoal {

/// out[i] = min over j != i of |x_j - x_i| (m), in double, for the `count` points xyz[3 i + 0,
/// 1, 2] (m, finite); 0 where another point coincides with point i. Throws
/// std::invalid_argument for fewer than two points or a coordinate that is not finite.
void nearest_neighbour_distances(const double* xyz, int count, double* out);

}  // namespace shoal
