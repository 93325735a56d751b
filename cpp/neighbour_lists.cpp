#include "neighbour_lists.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>

#include "simd_path.h"

namespace shoal {

namespace {

// Room for a block's lists to start with (entries a slot); they grow as needed and keep their
// storage, so rebuilding allocates nothing once the school has settled.
constexpr int kInitialEntriesPerSlot = 48;
// The list rebuild's grid cells: as wide as a typical list's reach across the rows (y and z)
// and a quarter of that along them (x). A fish's scan then covers nine rows, as with cubes,
// but each row's run overshoots the reach by a quarter cell at most instead of up to a
// whole one: at 10,000 fish a rebuild takes 16 - 20 % fewer instructions than with cubes
// (bench/instructions.py), and an eighth of a cell would save 3 % more.
constexpr int kGridXDivisions = 4;

std::atomic<bool> nearby_skin_bound{true};

// Each of a box grid's values (dims, x fastest) made the largest within k boxes of it along
// `axis` (round a periodic grid, clamped at the ends of another); `line` is scratch.
void widen_along(int axis, int k, const int dims[3], bool periodic, std::vector<float>* values,
                 std::vector<float>* line) {
  const int n = dims[axis];
  if (n == 1) return;
  const int stride[3] = {1, dims[0], dims[0] * dims[1]};
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;  // the other two axes
  line->resize(n);
  std::vector<float>& was = *line;
  for (int ib = 0; ib < dims[b]; ++ib) {
    for (int ic = 0; ic < dims[c]; ++ic) {
      float* const v = values->data() + ib * stride[b] + ic * stride[c];
      for (int i = 0; i < n; ++i) was[i] = v[i * stride[axis]];
      if (2 * k + 1 >= n) {  // every box's window is the whole line
        const float widest = *std::max_element(was.begin(), was.end());
        for (int i = 0; i < n; ++i) v[i * stride[axis]] = widest;
        continue;
      }
      for (int i = 0; i < n; ++i) {
        float widest = 0.0f;
        if (periodic) {
          for (int j = i - k; j <= i + k; ++j) widest = std::max(widest, was[(j + n) % n]);
        } else {
          for (int j = std::max(0, i - k); j <= std::min(n - 1, i + k); ++j) widest = std::max(widest, was[j]);
        }
        v[i * stride[axis]] = widest;
      }
    }
  }
}

}  // namespace

void set_nearby_skin_bound(bool enabled) { nearby_skin_bound.store(enabled); }

void fill_snapshot(const std::vector<int>& order, const std::vector<Kinematics>& state,
                   const std::vector<FishTraits>& traits, Snapshot* snapshot, ThreadPool& pool) {
  const int n = int(order.size());
  snapshot->resize(n);
  pool.parallel_for(n, [&](int begin, int end) {
    for (int s = begin; s < end; ++s) {
      const Kinematics& k = state[order[s]];
      snapshot->x[s] = k.position.x;
      snapshot->y[s] = k.position.y;
      snapshot->z[s] = k.position.z;
      float* r = &snapshot->record[std::size_t(kRecordFloats) * s];
      r[kRecordX] = k.position.x;
      r[kRecordY] = k.position.y;
      r[kRecordZ] = k.position.z;
      r[kRecordHx] = k.heading.x;
      r[kRecordHy] = k.heading.y;
      r[kRecordHz] = k.heading.z;
      r[kRecordLength] = traits[order[s]].length;
      r[kRecordSpeed] = k.speed;
    }
  }, kStreamingGrain);
}

// Lists or a grid. Per fish and substep, lists cost their scan S_l plus a rebuild B shared over
// the L substeps they last; a grid with cells of the perception radius and no skins, rebuilt
// every substep, costs its build and scan G. The grid is cheaper while L < B / (G - S_l). Counted
// at 10,000 fish with a predator through them at 6 m/s (the lists' skins wide, B about 2,700
// instructions, G - S_l about 870): L < 3.1. So lists that last two substeps or fewer, twice
// running, give way to the grid; while scanning, the skins are still set and the rebuild test
// still run (set_reference, moved_beyond_skin, cheap next to either), and lists come back once
// lists set then would have lasted three substeps. Over the scatter's 150 substeps that is 3,911
// -> 3,467 instructions a fish-step (coming back at four substeps 3,479; scanning after lists of
// three substeps, back at four 3,482, at five 3,504); a school swimming calmly (lists lasting
// about eight substeps) never scans.
bool NeighbourLists::update(const std::vector<Kinematics>& state, const std::vector<FishTraits>& traits,
                            float max_length, const SkinRule& skin, const Coefficients& c,
                            const glm::dvec3& mean_position, ThreadPool& pool) {
  // The school's mean move since the rebuild: the mean position now less the mean then.
  const glm::vec3 drift(mean_position - built_mean_);
  const bool stale = !valid_ || skin != rule_ || int(built_at_.size()) != int(state.size());
  if (stale) {
    scanning_ = false;
    short_runs_ = 0;
  } else if (!moved_beyond_skin(state, drift, pool)) {
    ++served_;
    if (!scanning_) {
      fill_snapshot(grid_.order(), state, traits, &snapshot_, pool);
      return false;
    }
    if (served_ < kListsLastAgain) {
      scan(state, traits, max_length, c, pool);
      return false;
    }
    scanning_ = false;  // lists would last again
    short_runs_ = 0;
  } else if (!scanning_) {
    short_runs_ = served_ <= kListsShortLived ? short_runs_ + 1 : 0;
    scanning_ = short_runs_ >= 2;
  }
  rule_ = skin;
  served_ = 1;
  if (scanning_) {
    set_reference(state, mean_position, pool);
    scan(state, traits, max_length, c, pool);
    return false;
  }
  rebuild(state, traits, max_length, c, mean_position, pool);
  return true;
}

float NeighbourLists::set_reference(const std::vector<Kinematics>& state, const glm::dvec3& mean_position,
                                    ThreadPool& pool) {
  const float mean_skin = set_skins(state, pool);
  built_at_.resize(state.size());
  pool.parallel_for(int(state.size()), [&](int begin, int end) {
    for (int i = begin; i < end; ++i) built_at_[i] = state[i].position;
  }, kStreamingGrain);
  built_mean_ = mean_position;
  return mean_skin;
}

void NeighbourLists::scan(const std::vector<Kinematics>& state, const std::vector<FishTraits>& traits,
                          float max_length, const Coefficients& c, ThreadPool& pool) {
  grid_.build(&state[0].position.x, int(sizeof(Kinematics) / sizeof(float)), int(state.size()),
              c.perception_radius * max_length, kGridXDivisions, &pool);
  fill_snapshot(grid_.order(), state, traits, &snapshot_, pool);
  ++scanned_;
}

void NeighbourLists::adopt_slot_order(ThreadPool& pool) {
  // The rebuild's positions and skins, now by slot: the snapshot holds the one, slot_skin_ the other.
  pool.parallel_for(int(built_at_.size()), [&](int begin, int end) {
    for (int s = begin; s < end; ++s) {
      built_at_[s] = glm::vec3(snapshot_.x[s], snapshot_.y[s], snapshot_.z[s]);
      skin_[s] = slot_skin_[s];
    }
  }, kStreamingGrain);
  grid_.adopt_sorted_order();
}

bool NeighbourLists::moved_beyond_skin(const std::vector<Kinematics>& state, const glm::vec3& drift,
                                       ThreadPool& pool) const {
  std::atomic<bool> beyond{false};
  pool.parallel_for(int(state.size()), [&](int begin, int end) {
    bool any = false;
    for (int i = begin; i < end; ++i) {
      const glm::vec3 moved = (state[i].position - built_at_[i]) - drift;
      // The skin less a thousandth of it: far more than the rounding of the distance tests.
      const float limit = 0.999f * skin_[i];
      any |= !(glm::dot(moved, moved) <= limit * limit);  // NaN rebuilds too
    }
    if (any) beyond.store(true, std::memory_order_relaxed);
  }, kStreamingGrain);
  return beyond.load(std::memory_order_relaxed);
}

float NeighbourLists::set_skins(const std::vector<Kinematics>& state, ThreadPool& pool) {
  const int n = int(state.size());
  skin_.resize(n);
  max_skin_ = 0.0f;
  // (The sums in double, over the threads in fixed blocks: the same whatever the thread count.)
  const glm::dvec3 velocity_sum =
      ordered_sum(pool, n, &vector_sums_, [&](int i) { return glm::dvec3(state[i].speed * state[i].heading); });
  const glm::vec3 mean_velocity = n > 0 ? glm::vec3(velocity_sum / double(n)) : glm::vec3(0.0f);
  // Each fish's velocity difference, held in skin_ until the time it is taken over is known.
  const double spread2 = ordered_sum(pool, n, &scalar_sums_, [&](int i) {  // m^2/s^2
    const glm::vec3 d = state[i].speed * state[i].heading - mean_velocity;
    skin_[i] = glm::length(d);
    return double(glm::dot(d, d));
  });
  // The best skin s balances reading longer lists against rebuilding more often. Per substep
  // the lists cost about a N0 (1 + 6 s / R) (entries grow with the shell, s << R) and the
  // rebuilds b v / s (v: how fast the distances change, so a rebuild every s / v); the sum is
  // least at s = sqrt(b v R / (6 a N0)), which grows as the square root of v. So the time a
  // fish's velocity difference is taken over goes as one over the square root of the school's
  // (root mean square; floored at a quarter of the typical, where the lists would last long
  // anyway): a disordered school, whose differences are about its speed, gets narrower skins
  // than a fixed time would give it. Counted at 10,000 fish: a school spawned with random
  // headings 2718 -> 2598 instructions a fish-step (2639 with the skins of speed alone), the
  // default (polarized) school unchanged.
  const double spread = n > 0 ? std::sqrt(spread2 / n) : 0.0;
  const float time = float(rule_.time * std::sqrt(rule_.typical / std::max(spread, 0.25 * rule_.typical)));
  const double sum = ordered_sum(pool, n, &scalar_sums_, [&](int i) {
    const float s = rule_.base + time * skin_[i];
    skin_[i] = s >= rule_.base ? std::min(s, rule_.most) : rule_.base;  // NaN: the base
    return double(skin_[i]);
  });
  for (int i = 0; i < n; ++i) max_skin_ = std::max(max_skin_, skin_[i]);
  return n > 0 ? float(sum / n) : 0.0f;
}

void NeighbourLists::rebuild(const std::vector<Kinematics>& state, const std::vector<FishTraits>& traits,
                             float max_length, const Coefficients& c, const glm::dvec3& mean_position,
                             ThreadPool& pool) {
  const int n = int(state.size());
  const float mean_skin = set_reference(state, mean_position, pool);
  // Grid cells as wide as a typical list's reach, R_max + 2 mean skin: the few fast fish's wider
  // reach spans more cells.
  grid_.build(&state[0].position.x, int(sizeof(Kinematics) / sizeof(float)), n,
              c.perception_radius * max_length + 2.0f * mean_skin, kGridXDivisions, &pool);
  fill_snapshot(grid_.order(), state, traits, &snapshot_, pool);
  slot_skin_.assign(n + kSnapshotPadding, 0.0f);
  pool.parallel_for(n, [&](int begin, int end) {
    for (int s = begin; s < end; ++s) slot_skin_[s] = skin_[grid_.order()[s]];
  }, kStreamingGrain);
  set_nearby_skins(c.perception_radius * max_length + 2.0f * max_skin_);
  const int blocks = (n + kListBlock - 1) / kListBlock;
  blocks_.resize(blocks);
  block_data_.resize(blocks);
  begin_.resize(n);
  size_.resize(n);
  pool.parallel_for(
      blocks, [&](int b0, int b1) {
        for (int b = b0; b < b1; ++b) build_block(b, c);
      },
      1);
  valid_ = true;
  ++rebuilds_;
}

// Fish i's list holds the fish j within R_i + s_i + s_j, so the scan round it reaches R_i + s_i
// plus the widest skin it may meet. That was the school's widest, which one straggler sets for
// every fish (at 100,000 fish the widest skin was twice the widest of 99.9 % of them, 0.16 against
// 0.08 L, so every scan reached 16 % further). Any such j is within R_max + 2 s_max of fish i,
// so its cell is within k = ceil(that / cell side) + 1 cells of fish i's cell along each axis
// (the one more for the cell coordinate's rounding and the scan's widening by 1e-5), and the
// widest skin of those cells bounds s_j. Kept per box of cells about as long as wide (f cells
// along x, the grid's shorter axis, one along y and z), which are within ceil(k / f) + 1 boxes
// (k where f is 1) also across the wrap of a periodic grid, whose last box may be short: each
// box's widest skin, then the widest over that many boxes along x, y and z in turn (a box
// filter's maximum is separable). The lists are the same, entry for entry and in order: the
// kernel's test is the pair's own, and a narrower scan visits a subset of the same rows in the
// same order, and of the same runs.
void NeighbourLists::set_nearby_skins(float reach) {
  nearby_skin_.resize(slot_skin_.size());
  if (!nearby_skin_bound.load(std::memory_order_relaxed)) {
    std::fill(nearby_skin_.begin(), nearby_skin_.end(), max_skin_);
    return;
  }
  const GridView g = grid_.view();
  const float widest_side = 1.0f / std::min({g.inverse_cell_size[0], g.inverse_cell_size[1], g.inverse_cell_size[2]});
  int f[3], dims[3], reach_boxes[3];
  for (int a = 0; a < 3; ++a) {
    f[a] = std::max(1, int(std::lround(widest_side * g.inverse_cell_size[a])));
    dims[a] = (g.dims[a] + f[a] - 1) / f[a];
    const int k = int(std::ceil(reach * g.inverse_cell_size[a] * (1.0f + 1e-5f))) + 1;
    reach_boxes[a] = f[a] == 1 ? k : (k + f[a] - 1) / f[a] + 1;
  }
  const int boxes = dims[0] * dims[1] * dims[2];
  const std::size_t room = std::size_t(grid_.cell_capacity());  // no allocation on later rebuilds
  if (box_skin_.capacity() < room) box_skin_.reserve(room);
  if (line_skin_.capacity() < room) line_skin_.reserve(room);
  box_skin_.assign(boxes, 0.0f);
  // A box's cells in one row along x hold one run of slots: visit(box, first slot, end).
  const auto for_each_box_run = [&](auto&& visit) {
    for (int cz = 0; cz < g.dims[2]; ++cz) {
      for (int cy = 0; cy < g.dims[1]; ++cy) {
        const int row = g.dims[0] * (cy + g.dims[1] * cz), boxes_row = dims[0] * (cy / f[1] + dims[1] * (cz / f[2]));
        for (int bx = 0; bx < dims[0]; ++bx) {
          const int cells_end = std::min(g.dims[0], (bx + 1) * f[0]);
          visit(boxes_row + bx, g.cell_start[row + bx * f[0]], g.cell_start[row + cells_end]);
        }
      }
    }
  };
  for_each_box_run([&](int box, int begin, int end) {
    float widest = box_skin_[box];
    for (int s = begin; s < end; ++s) widest = std::max(widest, slot_skin_[s]);
    box_skin_[box] = widest;
  });
  for (int a = 0; a < 3; ++a) widen_along(a, reach_boxes[a], dims, g.periodic != 0, &box_skin_, &line_skin_);
  for_each_box_run([&](int box, int begin, int end) { std::fill(&nearby_skin_[0] + begin, &nearby_skin_[0] + end, box_skin_[box]); });
}

void NeighbourLists::build_block(int block, const Coefficients& c) {
  const int n = int(begin_.size());
  const NeighbourData data = neighbour_data(snapshot_, grid_, c);
  std::vector<int>& entries = blocks_[block];
  if (entries.empty()) entries.resize(std::size_t(kListBlock) * kInitialEntriesPerSlot);
  int used = 0;
  const int end = std::min(n, (block + 1) * kListBlock);
  for (int s = block * kListBlock; s < end; ++s) {
    const float radius =
        c.perception_radius * snapshot_.record[std::size_t(kRecordFloats) * s + kRecordLength] + slot_skin_[s];
    int found = 0;
    for (;;) {
      const int capacity = int(entries.size()) - used - kListPadding;
      found = kernels().list_neighbours(data, s, radius, slot_skin_.data(), nearby_skin_[s], entries.data() + used,
                                        capacity);
      if (found + kListPadding <= capacity) break;
      entries.resize(std::max(2 * entries.size(), std::size_t(used) + found + 3 * kListPadding));
    }
    begin_[s] = used;
    size_[s] = found;
    used += found;
  }
  std::fill(entries.begin() + used, entries.begin() + used + kListPadding, 0);
  block_data_[block] = entries.data();
}

NeighbourLists::Contents NeighbourLists::contents() const {
  Contents c;
  if (scanning_ || !valid_) return c;
  const int n = int(begin_.size());
  c.lists.resize(n);
  for (int s = 0; s < n; ++s) {
    const int* list = block_data_[s / kListBlock] + begin_[s];
    for (int k = 0; k < size_[s]; ++k) c.lists[s].push_back(list[k] >> kRecordShift);
    c.positions.insert(c.positions.end(), {built_at_[s].x, built_at_[s].y, built_at_[s].z});
    c.skins.push_back(slot_skin_[s]);
    c.lengths.push_back(snapshot_.record[std::size_t(kRecordFloats) * s + kRecordLength]);
    c.nearby_skins.push_back(nearby_skin_[s]);
  }
  return c;
}

NeighbourListView NeighbourLists::view() const {
  NeighbourListView v;
  if (scanning_) return v;
  v.blocks = block_data_.data();
  v.begin = begin_.data();
  v.size = size_.data();
  return v;
}

}  // namespace shoal
