#include "spatial_hash.h"

#include <algorithm>

namespace shoal {

void SpatialHash::build(const float* xyz, int count, float cell_size) {
  cell_size_ = cell_size;
  inverse_cell_size_ = 1.0f / cell_size;
  std::uint32_t table_size = 64;
  while (table_size < 2u * static_cast<std::uint32_t>(count)) table_size *= 2;
  mask_ = table_size - 1;

  bucket_of_point_.resize(count);
  order_.resize(count);
  bucket_start_.assign(table_size + 1, 0);

  for (int i = 0; i < count; ++i) {
    const float* p = xyz + 3 * i;
    bucket_of_point_[i] = bucket(cell_coordinate(p[0]), cell_coordinate(p[1]), cell_coordinate(p[2]));
    ++bucket_start_[bucket_of_point_[i] + 1];
  }
  for (std::uint32_t b = 0; b < table_size; ++b) bucket_start_[b + 1] += bucket_start_[b];
  // Scatter in increasing point index, so each bucket's range is sorted by index: the order,
  // and with it every sum over neighbours, does not depend on anything but the positions.
  // bucket_start_[b] is used as the insertion cursor and restored afterwards.
  for (int i = 0; i < count; ++i) order_[bucket_start_[bucket_of_point_[i]]++] = i;
  for (std::uint32_t b = table_size; b > 0; --b) bucket_start_[b] = bucket_start_[b - 1];
  bucket_start_[0] = 0;
}

}  // namespace shoal
