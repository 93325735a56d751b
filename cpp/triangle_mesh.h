// A static triangle mesh (obstacles, a tank) with a bounding-volume hierarchy for the two
// queries fish make of it: the closest point within a radius, and the first crossing of a
// segment.
//
// The hierarchy is a binary tree of axis-aligned boxes, built once by splitting each node's
// triangles at the median of their centroids along the box's longest axis, down to a few
// triangles a leaf. Queries walk it with a small fixed stack and prune every box that cannot
// hold a better answer, so a query costs O(log T) for T triangles instead of a loop over all.
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <vector>

namespace shoal {

class TriangleMesh {
 public:
  TriangleMesh() = default;

  /// vertices: V x 3 floats (m, world space); triangles: T x 3 vertex indices. Throws
  /// std::invalid_argument on an index out of range or a non-finite vertex. Degenerate
  /// (zero-area) triangles are dropped.
  TriangleMesh(const float* vertices, int vertex_count, const std::int32_t* triangles, int triangle_count);

  bool empty() const { return triangles_.empty(); }
  int triangle_count() const { return static_cast<int>(triangles_.size()); }
  glm::vec3 bounds_min() const { return empty() ? glm::vec3(0.0f) : nodes_[0].lo; }
  glm::vec3 bounds_max() const { return empty() ? glm::vec3(0.0f) : nodes_[0].hi; }

  /// Closest point of the mesh to p no farther than max_distance (m). False if none.
  /// out_normal: the unit normal of the triangle it lies on, oriented toward p.
  bool closest_point(const glm::vec3& p, float max_distance, glm::vec3* out_point, glm::vec3* out_normal) const;

  /// First crossing of the segment a -> b with a triangle: out_t in [0, 1] along it, and the
  /// triangle's unit normal oriented back toward a. False if the segment crosses nothing.
  bool first_hit(const glm::vec3& a, const glm::vec3& b, float* out_t, glm::vec3* out_normal) const;

  /// Whether p lies inside the closed surface (crossings of a ray from p, counted mod 2).
  /// Meaningful for closed meshes only.
  bool contains(const glm::vec3& p) const;

 private:
  struct Triangle {
    glm::vec3 a, b, c;
    glm::vec3 normal;  // unit, by the winding a, b, c
  };
  struct Node {
    glm::vec3 lo, hi;
    int first;  // leaf: first triangle; inner: index of the left child (right is first + 1)
    int count;  // leaf: number of triangles; inner: 0
  };

  void build();
  int count_crossings(const glm::vec3& origin, const glm::vec3& direction) const;

  std::vector<Triangle> triangles_;
  std::vector<Node> nodes_;
};

}  // namespace shoal
