#include "triangle_mesh.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "params.h"

namespace shoal {

namespace {

constexpr int kLeafSize = 4;
constexpr int kStackSize = 64;  // depth of a median-split tree over 2^31 triangles is 31

// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5): find the
// Voronoi region of p among the vertices, edges and face, by barycentric signs.
glm::vec3 closest_on_triangle(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::vec3 ab = b - a, ac = c - a, ap = p - a;
  const float d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0f && d2 <= 0.0f) return a;
  const glm::vec3 bp = p - b;
  const float d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0f && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) return a + (d1 / (d1 - d3)) * ab;
  const glm::vec3 cp = p - c;
  const float d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0f && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) return a + (d2 / (d2 - d6)) * ac;
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.0f && (d4 - d3) >= 0.0f && (d5 - d6) >= 0.0f) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const float denom = 1.0f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Segment o + t d, t in [0, t_max], against triangle abc (Moller & Trumbore 1997). Edges are
// inclusive, with a little slack, so a segment through a shared edge cannot slip between the
// two triangles.
bool segment_triangle(const glm::vec3& o, const glm::vec3& d, float t_max, const glm::vec3& a, const glm::vec3& b,
                      const glm::vec3& c, float* out_t) {
  constexpr float kSlack = 1e-6f;
  const glm::vec3 e1 = b - a, e2 = c - a;
  const glm::vec3 q = glm::cross(d, e2);
  const float det = glm::dot(e1, q);
  if (std::fabs(det) < 1e-20f) return false;  // parallel to the plane
  const float inv = 1.0f / det;
  const glm::vec3 s = o - a;
  const float u = glm::dot(s, q) * inv;
  if (u < -kSlack || u > 1.0f + kSlack) return false;
  const glm::vec3 r = glm::cross(s, e1);
  const float v = glm::dot(d, r) * inv;
  if (v < -kSlack || u + v > 1.0f + kSlack) return false;
  const float t = glm::dot(e2, r) * inv;
  if (t < 0.0f || t > t_max) return false;
  *out_t = t;
  return true;
}

float box_distance2(const glm::vec3& p, const glm::vec3& lo, const glm::vec3& hi) {
  const glm::vec3 d = glm::max(glm::max(lo - p, p - hi), glm::vec3(0.0f));
  return glm::dot(d, d);
}

// Whether o + t d meets the box for some t in [0, t_max] (slab test).
bool segment_meets_box(const glm::vec3& o, const glm::vec3& inv_d, float t_max, const glm::vec3& lo, const glm::vec3& hi) {
  float t0 = 0.0f, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    float near = (lo[a] - o[a]) * inv_d[a];
    float far = (hi[a] - o[a]) * inv_d[a];
    if (near > far) std::swap(near, far);
    if (std::isnan(near) || std::isnan(far)) {  // 0 * inf: the segment lies in a slab plane
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

TriangleMesh::TriangleMesh(const float* vertices, int vertex_count, const std::int32_t* triangles, int triangle_count) {
  for (int i = 0; i < vertex_count; ++i) validate_point("obstacle vertices", vertices + 3 * i, " at vertex " + std::to_string(i));
  triangles_.reserve(triangle_count);
  for (int t = 0; t < triangle_count; ++t) {
    glm::vec3 corner[3];
    for (int k = 0; k < 3; ++k) {
      const std::int32_t v = triangles[3 * t + k];
      if (v < 0 || v >= vertex_count) {
        throw std::invalid_argument("obstacle triangle " + std::to_string(t) + " has vertex index " + std::to_string(v) +
                                    ", outside [0, " + std::to_string(vertex_count) + ")");
      }
      corner[k] = glm::vec3(vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]);
    }
    const glm::vec3 n = glm::cross(corner[1] - corner[0], corner[2] - corner[0]);
    const float area2 = glm::length(n);
    if (!(area2 > 0.0f)) continue;
    triangles_.push_back({corner[0], corner[1], corner[2], n / area2});
  }
  build();
}

void TriangleMesh::build() {
  nodes_.clear();
  if (triangles_.empty()) return;
  nodes_.reserve(2 * triangles_.size() / kLeafSize + 2);
  nodes_.push_back({glm::vec3(0.0f), glm::vec3(0.0f), 0, int(triangles_.size())});
  std::vector<int> todo = {0};
  while (!todo.empty()) {
    const int index = todo.back();
    todo.pop_back();
    const int first = nodes_[index].first, count = nodes_[index].count;
    glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
    for (int t = first; t < first + count; ++t) {
      for (const glm::vec3& p : {triangles_[t].a, triangles_[t].b, triangles_[t].c}) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
      }
    }
    nodes_[index].lo = lo;
    nodes_[index].hi = hi;
    if (count <= kLeafSize) continue;
    const glm::vec3 extent = hi - lo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    const int middle = first + count / 2;
    std::nth_element(triangles_.begin() + first, triangles_.begin() + middle, triangles_.begin() + first + count,
                     [axis](const Triangle& u, const Triangle& v) {
                       return u.a[axis] + u.b[axis] + u.c[axis] < v.a[axis] + v.b[axis] + v.c[axis];
                     });
    const int left = int(nodes_.size());
    nodes_.push_back({glm::vec3(0.0f), glm::vec3(0.0f), first, middle - first});
    nodes_.push_back({glm::vec3(0.0f), glm::vec3(0.0f), middle, first + count - middle});
    nodes_[index].first = left;
    nodes_[index].count = 0;
    todo.push_back(left);
    todo.push_back(left + 1);
  }
}

bool TriangleMesh::closest_point(const glm::vec3& p, float max_distance, glm::vec3* out_point,
                                 glm::vec3* out_normal) const {
  if (empty()) return false;
  float best2 = max_distance * max_distance;
  int best = -1;
  glm::vec3 best_point(0.0f);
  int stack[kStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (box_distance2(p, node.lo, node.hi) > best2) continue;
    if (node.count > 0) {
      for (int t = node.first; t < node.first + node.count; ++t) {
        const Triangle& tri = triangles_[t];
        const glm::vec3 q = closest_on_triangle(p, tri.a, tri.b, tri.c);
        const float d2 = glm::dot(q - p, q - p);
        if (d2 < best2 || (d2 == best2 && best < 0)) {
          best2 = d2;
          best = t;
          best_point = q;
        }
      }
      continue;
    }
    // Push the farther child first, so the nearer is searched first and prunes more.
    const int l = node.first, r = node.first + 1;
    const bool left_nearer = box_distance2(p, nodes_[l].lo, nodes_[l].hi) <= box_distance2(p, nodes_[r].lo, nodes_[r].hi);
    stack[top++] = left_nearer ? r : l;
    stack[top++] = left_nearer ? l : r;
  }
  if (best < 0) return false;
  *out_point = best_point;
  const glm::vec3 n = triangles_[best].normal;
  *out_normal = glm::dot(p - best_point, n) >= 0.0f ? n : -n;
  return true;
}

bool TriangleMesh::first_hit(const glm::vec3& a, const glm::vec3& b, float* out_t, glm::vec3* out_normal) const {
  if (empty()) return false;
  const glm::vec3 d = b - a;
  const glm::vec3 inv_d(1.0f / d.x, 1.0f / d.y, 1.0f / d.z);
  float best_t = 1.0f;
  int best = -1;
  int stack[kStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!segment_meets_box(a, inv_d, best_t, node.lo, node.hi)) continue;
    if (node.count > 0) {
      for (int t = node.first; t < node.first + node.count; ++t) {
        float hit = 0.0f;
        if (segment_triangle(a, d, best_t, triangles_[t].a, triangles_[t].b, triangles_[t].c, &hit) &&
            (best < 0 || hit < best_t)) {
          best_t = hit;
          best = t;
        }
      }
      continue;
    }
    stack[top++] = node.first + 1;
    stack[top++] = node.first;
  }
  if (best < 0) return false;
  *out_t = best_t;
  const glm::vec3 n = triangles_[best].normal;
  *out_normal = glm::dot(d, n) <= 0.0f ? n : -n;
  return true;
}

int TriangleMesh::count_crossings(const glm::vec3& origin, const glm::vec3& direction) const {
  const glm::vec3 inv_d(1.0f / direction.x, 1.0f / direction.y, 1.0f / direction.z);
  int crossings = 0;
  int stack[kStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!segment_meets_box(origin, inv_d, 1.0f, node.lo, node.hi)) continue;
    if (node.count > 0) {
      for (int t = node.first; t < node.first + node.count; ++t) {
        float hit = 0.0f;
        if (segment_triangle(origin, direction, 1.0f, triangles_[t].a, triangles_[t].b, triangles_[t].c, &hit)) ++crossings;
      }
      continue;
    }
    stack[top++] = node.first + 1;
    stack[top++] = node.first;
  }
  return crossings;
}

bool TriangleMesh::contains(const glm::vec3& p) const {
  if (empty()) return false;
  const glm::vec3 lo = bounds_min(), hi = bounds_max();
  if (glm::any(glm::lessThan(p, lo)) || glm::any(glm::greaterThan(p, hi))) return false;
  // Three rays in directions no axis-aligned model lines up with; the majority vote guards
  // against a ray grazing an edge and counting it twice.
  const float reach = 2.0f * glm::length(hi - lo) + 1.0f;
  const glm::vec3 directions[3] = {glm::normalize(glm::vec3(0.5773f, 0.5774f, 0.5775f)),
                                   glm::normalize(glm::vec3(-0.6123f, 0.3521f, 0.7091f)),
                                   glm::normalize(glm::vec3(0.2213f, -0.8512f, -0.4760f))};
  int inside = 0;
  for (const glm::vec3& d : directions) inside += count_crossings(p, reach * d) % 2;
  return inside >= 2;
}

}  // namespace shoal
