// Each point's distance to its nearest other point, exactly, in about O(N): the metric behind
// the school's nearest-neighbour distance (python/shoal/metrics.py), which a bake takes at every
// frame.
//
// The points go into a uniform grid (uniform_grid.h) of cells about as wide as the mean spacing
// over their bounding box. Each point's search walks the cells within a radius r of it
// (grid_for_each_run), starting at one cell width and doubling: every point it did not visit is
// farther than r, so the search stops once the nearest found is no farther than r (less a margin
// well above float rounding). Each doubling visits the earlier cells again, at most a seventh
// more work than visiting each once.
#pragma once

namespace shoal {

/// out[i] = min over j != i of |x_j - x_i| (m), in double, for the `count` points xyz[3 i + 0,
/// 1, 2] (m, finite); 0 where another point coincides with point i. Throws
/// std::invalid_argument for fewer than two points or a coordinate that is not finite.
void nearest_neighbour_distances(const double* xyz, int count, double* out);

}  // namespace shoal
