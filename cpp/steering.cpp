#include "steering.h"

#include "neighbour_kernel.h"
#include "simd_path.h"

namespace shoal {

void Snapshot::resize(int n) {
  // Padded: the neighbour kernel reads eight lanes at a time and masks those past the end.
  for (std::vector<float>* v : {&x, &y, &z}) v->resize(n + kSnapshotPadding);
  record.resize(std::size_t(kRecordFloats) * (n + kSnapshotPadding));
}

NeighbourData neighbour_data(const Snapshot& s, const UniformGrid& grid, const Coefficients& c,
                             const NeighbourListView& lists) {
  return NeighbourData{s.x.data(), s.y.data(), s.z.data(), s.record.data(), grid.view(), lists,
                       c.perception_radius, c.optimal_distance, c.collision_distance, c.body_half_width,
                       c.body_half_height, c.cos_half_view, contact_early_outs() ? 0 : 1};
}

void sense_neighbours(const Snapshot& s, const UniformGrid& grid, const Coefficients& c, int begin, int end,
                      float* out, const NeighbourListView& lists) {
  kernels().sense_neighbours(neighbour_data(s, grid, c, lists), begin, end, out);
}

}  // namespace shoal
