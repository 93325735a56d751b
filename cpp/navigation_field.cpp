#include "navigation_field.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

namespace shoal {

namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();
// Half the diagonal of a unit cell, and a hair more: see the header for why edges between free
// cells then never cross a triangle.
constexpr float kClearance = 0.8660254037844386f * 1.001f;
// How far past the last cell down the field a fish looks for the farthest point it sees.
constexpr int kPull = 8;

}  // namespace

void NavigationField::lay_out(const glm::vec3& lo, const glm::vec3& hi, float cell,
                              std::shared_ptr<const TriangleMesh> obstacles,
                              std::shared_ptr<const TriangleMesh> container) {
  if (!(cell > 0.0f && std::isfinite(cell))) throw std::invalid_argument("navigation cell size must be positive and finite");
  for (int a = 0; a < 3; ++a) {
    if (!(std::isfinite(lo[a]) && std::isfinite(hi[a]) && lo[a] <= hi[a])) {
      throw std::invalid_argument("navigation field bounds must be finite with lo <= hi");
    }
  }
  obstacles_ = std::move(obstacles);
  container_ = std::move(container);
  // Cells of side `cell`, grown by the cube root of the excess until the count fits: first to
  // at most kMaxCells along the longest side, so that no count overflows (a 20 km box in
  // millimetre cells is 8e21 cells), counted in double.
  const glm::vec3 size = hi - lo;
  cell = std::max(cell, std::max({size.x, size.y, size.z}) / float(kMaxCells));
  for (;;) {
    double total = 1.0;
    for (int a = 0; a < 3; ++a) {
      dims_[a] = std::max(1, int(std::ceil(size[a] / cell)));
      total *= dims_[a];
    }
    if (total <= kMaxCells) break;
    cell *= 1.001f * float(std::cbrt(total / kMaxCells));
  }
  cell_ = cell;
  clearance_ = kClearance * cell;
  // Centred on the box.
  lo_ = 0.5f * (lo + hi) - 0.5f * cell * glm::vec3(float(dims_[0]), float(dims_[1]), float(dims_[2]));
  const int n = dims_[0] * dims_[1] * dims_[2];
  blocked_.assign(n, 0);
  distance_.assign(n, kInfinity);
  next_.assign(n, -1);
  swept_ = false;
  glm::vec3 point, normal;
  for (int k = 0; k < dims_[2]; ++k) {
    for (int j = 0; j < dims_[1]; ++j) {
      for (int i = 0; i < dims_[0]; ++i) {
        const glm::vec3 c = centre(i, j, k);
        bool near = false;
        for (const TriangleMesh* mesh : {obstacles_.get(), container_.get()}) {
          near = near || (mesh != nullptr && mesh->closest_point(c, clearance_, &point, &normal));
        }
        blocked_[index(i, j, k)] = near ? 1 : 0;
      }
    }
  }
}

glm::vec3 NavigationField::centre(int i, int j, int k) const {
  return lo_ + cell_ * glm::vec3(float(i) + 0.5f, float(j) + 0.5f, float(k) + 0.5f);
}

void NavigationField::cell_of(const glm::vec3& p, int ijk[3]) const {
  for (int a = 0; a < 3; ++a) ijk[a] = std::min(dims_[a] - 1, int((p[a] - lo_[a]) / cell_));
}

bool NavigationField::covers(const glm::vec3& p, float cells) const {
  if (!laid_out()) return false;
  for (int a = 0; a < 3; ++a) {
    const float u = (p[a] - lo_[a]) / cell_;
    if (!(u >= cells && u <= float(dims_[a]) - cells)) return false;
  }
  return true;
}

bool NavigationField::clear(const glm::vec3& a, const glm::vec3& b) const {
  float t = 0.0f;
  glm::vec3 normal;
  for (const TriangleMesh* mesh : {obstacles_.get(), container_.get()}) {
    if (mesh != nullptr && mesh->first_hit(a, b, &t, &normal)) return false;
  }
  return true;
}

// The shortest swim along d for a fish that climbs at most max_pitch: max(|d|, |dz| / sin
// max_pitch) (header); infinite for any climb when the fish may not climb at all.
float NavigationField::edge_cost(const glm::vec3& d) const {
  const float level = glm::length(d);
  if (d.z == 0.0f) return level;
  if (inverse_sin_pitch_ == 0.0f) return kInfinity;
  return std::max(level, std::fabs(d.z) * inverse_sin_pitch_);
}

void NavigationField::seed(const glm::vec3& target) {
  // The free cells within 2 h + the clearance of the target that see it start at their own
  // distance to it: the target may lie in a blocked cell (beside a wall), and its neighbours
  // then still find it.
  const float reach = 2.0f * cell_ + clearance_;
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(0, int(std::floor((target[a] - reach - lo_[a]) / cell_)));
    hi[a] = std::min(dims_[a] - 1, int(std::floor((target[a] + reach - lo_[a]) / cell_)));
  }
  for (int k = lo[2]; k <= hi[2]; ++k) {
    for (int j = lo[1]; j <= hi[1]; ++j) {
      for (int i = lo[0]; i <= hi[0]; ++i) {
        const int c = index(i, j, k);
        const glm::vec3 p = centre(i, j, k);
        if (blocked_[c] || glm::length(p - target) > reach || !clear(p, target)) continue;
        // Climbing limit and all, except for a level school, which may still close the last
        // few cells' height on its target.
        distance_[c] = inverse_sin_pitch_ > 0.0f ? edge_cost(p - target) : glm::length(p - target);
        heap_.emplace_back(distance_[c], c);
      }
    }
  }
  std::make_heap(heap_.begin(), heap_.end(), std::greater<>());
}

bool NavigationField::sweep(const glm::vec3& target, float max_pitch) {
  if (!laid_out()) throw std::logic_error("NavigationField::sweep before lay_out");
  if (!(max_pitch >= 0.0f && max_pitch <= 1.5707964f)) throw std::invalid_argument("max_pitch must be in [0, pi/2] rad");
  target_ = target;
  const float s = std::sin(max_pitch);
  inverse_sin_pitch_ = s > 1e-6f ? 1.0f / s : 0.0f;
  std::fill(distance_.begin(), distance_.end(), kInfinity);
  std::fill(next_.begin(), next_.end(), -1);
  heap_.clear();  // keeps its capacity: a sweep allocates only while the frontier outgrows the last
  // The 26 neighbours: index offsets and the cost of each step.
  int offset[26], step[26][3];
  float cost[26];
  int m = 0;
  for (int dk = -1; dk <= 1; ++dk) {
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0 && dk == 0) continue;
        step[m][0] = di;
        step[m][1] = dj;
        step[m][2] = dk;
        offset[m] = (dk * dims_[1] + dj) * dims_[0] + di;
        cost[m] = edge_cost(cell_ * glm::vec3(float(di), float(dj), float(dk)));
        ++m;
      }
    }
  }
  seed(target);
  swept_ = !heap_.empty();
  // Dijkstra: the frontier is a min-heap of (distance, cell), so equal distances pop in cell
  // order and the field is the same on every run.
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
    const auto [d, c] = heap_.back();
    heap_.pop_back();
    if (d > distance_[c]) continue;  // a stale entry: the cell was reached shorter since
    const int i = c % dims_[0], j = (c / dims_[0]) % dims_[1], k = c / (dims_[0] * dims_[1]);
    for (int e = 0; e < 26; ++e) {
      const int ni = i + step[e][0], nj = j + step[e][1], nk = k + step[e][2];
      if (ni < 0 || nj < 0 || nk < 0 || ni >= dims_[0] || nj >= dims_[1] || nk >= dims_[2]) continue;
      const int v = c + offset[e];
      const float nd = d + cost[e];
      if (blocked_[v] || !(nd < distance_[v])) continue;
      distance_[v] = nd;
      next_[v] = c;
      heap_.emplace_back(nd, v);
      std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
    }
  }
  return swept_;
}

float NavigationField::distance(const glm::vec3& p) const {
  if (!swept_ || !covers(p)) return kInfinity;
  int ijk[3];
  cell_of(p, ijk);
  return distance_[index(ijk[0], ijk[1], ijk[2])];
}

int NavigationField::entry_cell(const glm::vec3& p) const {
  // The 27 cells round p's own, by the length of the way on through each: to its centre, then
  // down the field. The best few are tried in that order for a sight line from p (a fish beside
  // a thin wall may be next to cells on its far side).
  int ijk[3];
  cell_of(p, ijk);
  std::pair<float, int> candidates[27];
  int n = 0;
  for (int dk = -1; dk <= 1; ++dk) {
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        const int i = ijk[0] + di, j = ijk[1] + dj, k = ijk[2] + dk;
        if (i < 0 || j < 0 || k < 0 || i >= dims_[0] || j >= dims_[1] || k >= dims_[2]) continue;
        const int c = index(i, j, k);
        if (distance_[c] == kInfinity) continue;
        candidates[n++] = {distance_[c] + edge_cost(centre(i, j, k) - p), c};
      }
    }
  }
  std::sort(candidates, candidates + n);
  constexpr int kTries = 4;
  for (int t = 0; t < std::min(n, kTries); ++t) {
    const int c = candidates[t].second;
    const int i = c % dims_[0], j = (c / dims_[0]) % dims_[1], k = c / (dims_[0] * dims_[1]);
    if (clear(p, centre(i, j, k))) return c;
  }
  return -1;
}

glm::vec3 NavigationField::downhill(const glm::vec3& p) const {
  if (!swept_ || !covers(p)) return glm::vec3(0.0f);
  const int entry = entry_cell(p);
  if (entry < 0) return glm::vec3(0.0f);
  // The way on from the entry cell, up to kPull cells, ending at the target if it gets there.
  glm::vec3 way[kPull + 2];
  int m = 0;
  for (int c = entry; c >= 0 && m <= kPull; c = next_[c]) {
    way[m++] = centre(c % dims_[0], (c / dims_[0]) % dims_[1], c / (dims_[0] * dims_[1]));
    if (next_[c] < 0) way[m++] = target_;  // a seed sees the target
  }
  // String pulling, coarsely: aim at the farthest of the points at m - 1, (m - 1) / 2, ... that
  // p sees, else at the entry cell (which it sees). A few rays, not one per cell.
  glm::vec3 aim = way[0];
  for (int q = m - 1; q > 0; q /= 2) {
    if (clear(p, way[q])) {
      aim = way[q];
      break;
    }
  }
  const glm::vec3 to = aim - p;
  const float d = glm::length(to);
  return d > 1e-6f ? to / d : glm::vec3(0.0f);
}

}  // namespace shoal
