// The uniform grid as plain data, and the one way to walk it: which runs of sorted points lie
// in the cells a sphere touches.
//
// Shared by the grid (uniform_grid.h) and the SIMD kernels, which are compiled once per
// instruction set; so everything here is plain data or `static inline` (internal linkage: each
// translation unit has its own copy, and the linker cannot swap an AVX2 copy into the
// baseline path).
//
// Cells are boxes of side 1 / inverse_cell_size[a] along axis a (cubes, or shorter along x),
// counted from the points' lowest corner `origin`: cell (cx, cy, cz) is stored at
// cx + dims[0] (cy + dims[1] cz), x fastest, so a row of cells along x is one contiguous run of
// sorted points. When the points are spread wider than the cell budget allows, the grid is
// periodic: coordinates wrap modulo dims, far points share cells with near ones, and the
// caller's distance test rejects them (time, never correctness).
// Correctness needs only that the cell coordinate be the same function of a coordinate for
// building and for querying, and monotone in it.
#pragma once


namespace shoal {

struct GridView {
  const int* cell_start = nullptr;  // cells + 1 prefix sums: cell c holds sorted [start[c], start[c + 1])
  int dims[3] = {1, 1, 1};
  float origin[3] = {0.0f, 0.0f, 0.0f};  // m, the lowest corner of the points
  float inverse_cell_size[3] = {1.0f, 1.0f, 1.0f};  // 1/m, per axis
  int periodic = 0;
};

/// The cell coordinate floor((v - origin) / side), in float: monotone in v, the same for
/// building and querying. Clamped to +-2^28 (NaN to the low end), which keeps it monotone and differences in range.
static inline int grid_cell_coordinate(float v, float origin, float inverse_cell_size) {
  float c = (v - origin) * inverse_cell_size;
  c = c >= -268435456.0f ? c : -268435456.0f;
  c = c <= 268435456.0f ? c : 268435456.0f;
  const int t = int(c);                  // toward zero
  return t - (float(t) > c ? 1 : 0);     // floor
}

static inline int grid_wrap(int c, int n) {
  const int m = c % n;
  return m < 0 ? m + n : m;
}

/// Grid cell index of cell coordinates (wrapped on a periodic grid, clamped to the border of
/// another, which no built point lies beyond).
static inline int grid_cell_index(const GridView& g, int cx, int cy, int cz) {
  const int c[3] = {cx, cy, cz};
  int k[3];
  for (int a = 0; a < 3; ++a) {
    if (g.periodic) {
      k[a] = grid_wrap(c[a], g.dims[a]);
    } else {
      k[a] = c[a] < 0 ? 0 : (c[a] >= g.dims[a] ? g.dims[a] - 1 : c[a]);
    }
  }
  return k[0] + g.dims[0] * (k[1] + g.dims[1] * k[2]);
}

/// The cells [first, first + count) along one axis that the interval [lo, hi] (m) touches,
/// each distinct: clamped to a non-periodic grid, at most one full turn of a periodic one.
/// count is 0 when the interval misses a non-periodic grid.
static inline void grid_axis_span(const GridView& g, int axis, float lo, float hi, int* out_first, int* out_count) {
  const int a = grid_cell_coordinate(lo, g.origin[axis], g.inverse_cell_size[axis]);
  const int b = grid_cell_coordinate(hi, g.origin[axis], g.inverse_cell_size[axis]);
  const int n = g.dims[axis];
  if (g.periodic) {
    *out_first = grid_wrap(a, n);
    *out_count = b - a + 1 >= n ? n : b - a + 1;
    return;
  }
  const int first = a < 0 ? 0 : a;
  const int last = b >= n ? n - 1 : b;
  *out_first = first;
  *out_count = last >= first ? last - first + 1 : 0;
}

/// Calls visit(begin, end) for runs of sorted positions [begin, end) that together hold every
/// point of every cell meeting the cube of half-side `radius` (m) about p, each point once:
/// rows along x, z outermost, in a fixed order. The cube is widened by a relative 1e-5 so that
/// a point that passes a float distance test against `radius` is never in a cell outside it.
template <class Visit>
static inline void grid_for_each_run(const GridView& g, const float p[3], float radius, Visit&& visit) {
  const float reach = radius + radius * 1e-5f;
  int first[3], count[3];
  for (int a = 0; a < 3; ++a) {
    grid_axis_span(g, a, p[a] - reach, p[a] + reach, &first[a], &count[a]);
    if (count[a] == 0) return;
  }
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  // Along x: one run, or two where a periodic row wraps round.
  const int x_end = first[0] + count[0];
  const int x_runs = x_end > nx ? 2 : 1;
  for (int kz = 0; kz < count[2]; ++kz) {
    const int z = first[2] + kz >= nz ? first[2] + kz - nz : first[2] + kz;
    for (int ky = 0; ky < count[1]; ++ky) {
      const int y = first[1] + ky >= ny ? first[1] + ky - ny : first[1] + ky;
      const int row = nx * (y + ny * z);
      if (x_runs == 1) {
        const int begin = g.cell_start[row + first[0]];
        const int end = g.cell_start[row + x_end];
        if (begin != end) visit(begin, end);
      } else {
        const int begin = g.cell_start[row + first[0]];
        const int end = g.cell_start[row + nx];
        if (begin != end) visit(begin, end);
        const int begin2 = g.cell_start[row];
        const int end2 = g.cell_start[row + x_end - nx];
        if (begin2 != end2) visit(begin2, end2);
      }
    }
  }
}

}  // namespace shoal
