// Uniform grid over unbounded space, stored as a hash table of cells and rebuilt every step by
// a counting sort.
//
// Cells are cubes of side `cell_size`, at least the largest query radius, so every neighbour of
// a point lies in its own cell or one of the 26 around it. A cell's integer coordinates are
// hashed into one of `table_size` buckets (a power of two, at least twice the point count); the
// points are counting-sorted by bucket, so each bucket's points are one contiguous range of the
// sorted order. Two distant cells may share a bucket; their points are then candidates that the
// caller's distance test rejects, which costs time but never correctness. Memory is reserved
// once for the largest count seen: rebuilding allocates nothing.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace shoal {

class SpatialHash {
 public:
  /// Sorts `count` points (xyz interleaved, metres) into cells of side `cell_size` (m).
  void build(const float* xyz, int count, float cell_size);

  /// Sorted position -> original point index.
  const std::vector<int>& order() const { return order_; }

  /// Calls visit(begin, end) for each distinct bucket among the 27 cells around `xyz`, with
  /// [begin, end) a range of sorted positions, buckets in increasing order.
  template <class Visit>
  void for_each_nearby_range(const float* xyz, Visit&& visit) const;

 private:
  std::int64_t cell_coordinate(float v) const;
  std::uint32_t bucket(std::int64_t cx, std::int64_t cy, std::int64_t cz) const;

  float cell_size_ = 1.0f;
  float inverse_cell_size_ = 1.0f;
  std::uint32_t mask_ = 0;
  std::vector<std::uint32_t> bucket_of_point_;  // per original point
  std::vector<int> bucket_start_;               // table_size + 1 prefix sums
  std::vector<int> order_;
};

inline std::int64_t SpatialHash::cell_coordinate(float v) const {
  return static_cast<std::int64_t>(std::floor(static_cast<double>(v) * inverse_cell_size_));
}

inline std::uint32_t SpatialHash::bucket(std::int64_t cx, std::int64_t cy, std::int64_t cz) const {
  // Teschner et al. (2003) spatial hash: three large primes, xor-combined.
  const std::uint64_t h = static_cast<std::uint64_t>(cx) * 73856093ULL ^
                          static_cast<std::uint64_t>(cy) * 19349663ULL ^
                          static_cast<std::uint64_t>(cz) * 83492791ULL;
  return static_cast<std::uint32_t>((h ^ (h >> 29)) & mask_);
}

template <class Visit>
void SpatialHash::for_each_nearby_range(const float* xyz, Visit&& visit) const {
  const std::int64_t cx = cell_coordinate(xyz[0]);
  const std::int64_t cy = cell_coordinate(xyz[1]);
  const std::int64_t cz = cell_coordinate(xyz[2]);
  std::uint32_t buckets[27];
  int n = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) buckets[n++] = bucket(cx + dx, cy + dy, cz + dz);
  // Insertion sort, then skip repeats: each bucket visited once, in a fixed order.
  for (int a = 1; a < 27; ++a) {
    const std::uint32_t key = buckets[a];
    int b = a - 1;
    while (b >= 0 && buckets[b] > key) {
      buckets[b + 1] = buckets[b];
      --b;
    }
    buckets[b + 1] = key;
  }
  for (int a = 0; a < 27; ++a) {
    if (a > 0 && buckets[a] == buckets[a - 1]) continue;
    const int begin = bucket_start_[buckets[a]];
    const int end = bucket_start_[buckets[a] + 1];
    if (begin != end) visit(begin, end);
  }
}

}  // namespace shoal
