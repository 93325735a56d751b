"""The goal's navigation field (cpp/navigation_field.h): its distances against a closed form and a
brute-force sweep, its way round a wall against the hand-computed detour, and schools that use it
to find a goal behind a cove and behind a long wall."""

import heapq
import itertools

import numpy as np
import pytest

import meshes
import shoal

FPS = 24
CLEARANCE = np.sqrt(3) / 2 * 1.001  # cells: a mesh within this of a cell's centre blocks it


def f32(*p):
    return np.array(p, np.float32)


def centres(field):
    """(nx, ny, nz, 3) cell centres [m]."""
    h, o = field.cell_size, np.array(field.origin)
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in field.shape], indexing="ij"), axis=-1)
    return o + (idx + 0.5) * h


def seeds(field, target):
    """The cells the sweep starts from when nothing blocks them: within 2 h + the clearance of the
    target, each at its own distance from it (no climbing limit)."""
    c = centres(field)
    r = np.linalg.norm(c - target, axis=-1)
    return np.argwhere(r <= (2 + CLEARANCE) * field.cell_size), r


def test_empty_box_distance_is_the_26_neighbour_metric():
    # In open water the distance of a cell is min over the seeds s of |s - target| + the
    # 26-neighbour path length from s, whose closed form for cell offsets a >= b >= c is
    # h (sqrt(3) c + sqrt(2) (b - c) + (a - b)).
    field = shoal.NavigationField(f32(-1, -0.8, -0.6), f32(1, 0.8, 0.6), 0.1)
    assert field.shape == (20, 16, 12)
    target = f32(0.23, -0.11, 0.07)
    assert field.sweep(target)
    got = field.distances
    start, r = seeds(field, target)
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in field.shape], indexing="ij"), axis=-1)
    want = np.full(field.shape, np.inf)
    for s in start:
        a, b, c = np.sort(np.abs(idx - s), axis=-1)[..., ::-1].transpose(3, 0, 1, 2)
        octile = np.sqrt(3) * c + np.sqrt(2) * (b - c) + (a - b)
        want = np.minimum(want, r[tuple(s)] + field.cell_size * octile)
    np.testing.assert_allclose(got, want, rtol=1e-5)
    # And it is never shorter than the straight line, nor longer than the metric's worst, 12.8 %
    # (offsets in the ratio 1 : 0.41 : 0.32; 8.2 % in a plane, at 1 : 0.41).
    straight = np.linalg.norm(centres(field) - target, axis=-1)
    assert np.all(got >= straight * (1 - 1e-5)) and np.all(got <= straight * 1.129 + 1e-6)


def brute_force_sweep(field, target, max_pitch):
    """Dijkstra in Python over the free cells, each step costing max(|d|, |dz| / sin max_pitch)."""
    h, shape, free = field.cell_size, field.shape, ~field.blocked
    sin_p = np.sin(max_pitch)

    def cost(d):
        level = float(np.linalg.norm(d))
        if d[2] == 0:
            return level
        return np.inf if sin_p < 1e-6 else max(level, abs(d[2]) / sin_p)

    start, _ = seeds(field, target)
    c = centres(field)
    dist = np.full(shape, np.inf)
    heap = []
    for s in map(tuple, start):
        if free[s]:
            dist[s] = cost(c[s] - target)
            heap.append((dist[s], s))
    heapq.heapify(heap)
    steps = [d for d in itertools.product((-1, 0, 1), repeat=3) if d != (0, 0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for e in steps:
            v = tuple(np.add(u, e))
            if min(v) < 0 or any(v[a] >= shape[a] for a in range(3)) or not free[v]:
                continue
            nd = d + cost(h * np.array(e, float))
            if nd < dist[v]:
                dist[v] = nd
                heapq.heappush(heap, (nd, v))
    return dist


def test_sweep_round_a_slab_matches_brute_force_with_a_climbing_limit():
    # A slab across the middle of a small box: the way round it, over or under, costs the
    # climbing limit's max(|d|, |dz| / sin max_pitch) a step.
    v, t = meshes.box((-0.05, -0.3, -0.25), (0.05, 0.3, 0.25))
    field = shoal.NavigationField(f32(-0.6, -0.5, -0.4), f32(0.6, 0.5, 0.4), 0.1, shoal.Obstacles(v, t))
    target = f32(0.41, 0.02, -0.03)
    assert field.sweep(target, 0.5)
    want = brute_force_sweep(field, target, 0.5)
    got = field.distances
    assert np.array_equal(np.isinf(got), np.isinf(want))
    np.testing.assert_allclose(got[np.isfinite(got)], want[np.isfinite(want)], rtol=1e-5)
    assert np.isfinite(got[1, 5, 4]) and got[1, 5, 4] > 1.2  # behind the slab: the long way round


def taut_string_round_a_wall_end(source, target, corner, thickness, clearance):
    """The shortest level path from source (x < 0) to target (x > 0) round the end of a wall at
    x = 0 whose end has its edges at corner -+ thickness / 2 along x, keeping `clearance` from
    it: on each side a tangent to the circle of that radius round the edge and the arc from the
    tangent point up to the circle's top; between the two tops, the flat across the wall."""
    total = thickness
    for p, edge in ((source, corner - [thickness / 2, 0]), (target, corner + [thickness / 2, 0])):
        u = p - edge
        u[0] = -abs(u[0])  # the target's side mirrored onto the source's
        d = np.linalg.norm(u)
        bearing = np.arctan2(u[1], u[0]) % (2 * np.pi)  # in (pi/2, 3 pi/2): to the lower left
        arc = bearing - np.arccos(clearance / d) - np.pi / 2
        assert arc >= 0
        total += np.sqrt(d * d - clearance ** 2) + clearance * arc
    return total


def test_way_round_a_wall_is_the_hand_computed_detour():
    # A wall across the way, level swimming only (max_pitch 0): source and target each 1 m from
    # it, the wall 2 m wide. The way round its end keeps the clearance; the field's distance is
    # the taut string round it, to within a cell.
    h = 0.05
    v, t = meshes.box((-0.02, -1.0, -3.0), (0.02, 1.0, 3.0))
    field = shoal.NavigationField(f32(-1.6, -2.0, -0.05), f32(1.6, 2.0, 0.05), h, shoal.Obstacles(v, t))
    target = f32(1.0, 0.0, 0.0)
    assert field.sweep(target, 0.0)
    c = centres(field)
    i, j, k = np.unravel_index(np.argmin(np.linalg.norm(c - [-1.0, 0.0, 0.0], axis=-1)), field.shape)
    source = c[i, j, k, :2]
    want = taut_string_round_a_wall_end(source, target[:2], np.array([0.0, 1.0]), 0.04, CLEARANCE * h)
    got = field.distances[i, j, k]
    # To within a cell, and the lattice metric's own excess along the legs (each close to a
    # diagonal, so about 1 %).
    leg = np.abs([0.0, 1.0] - source) + [0, CLEARANCE * h]
    excess = (np.sqrt(2) * leg.min() + leg.max() - leg.min()) / np.linalg.norm(leg) - 1
    assert abs(got - want) < h + excess * want, (got, want, excess)
    assert got > np.linalg.norm(source - target[:2]) + 0.8  # it really goes round
    # Fish either side of the wall's middle head for the nearer end: up the y axis from above
    # the middle, down it from below.
    assert field.downhill(f32(-0.5, 0.3, 0.0))[1] > 0.5
    assert field.downhill(f32(-0.5, -0.3, 0.0))[1] < -0.5


def test_inside_a_closed_obstacle_and_outside_a_tank_are_never_reached():
    rock = shoal.Obstacles(*meshes.box((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)))
    v, t = meshes.box((-1.5, -1.5, -1.5), (1.5, 1.5, 1.5))
    tank = shoal.Obstacles(v, t[:, ::-1].copy())
    field = shoal.NavigationField(f32(-2, -2, -2), f32(2, 2, 2), 0.1, rock, tank)
    assert field.sweep(f32(1.0, 1.0, 1.0))
    c = centres(field)
    reached = np.isfinite(field.distances)
    inside_rock = np.all(np.abs(c) < 0.5, axis=-1)
    outside_tank = np.any(np.abs(c) > 1.5, axis=-1)
    assert not reached[inside_rock].any() and not reached[outside_tank].any()
    between = ~inside_rock & ~outside_tank & ~field.blocked
    assert reached[between].all()
    # The downhill way from anywhere reached is a unit vector; from outside the lattice, none.
    assert abs(np.linalg.norm(field.downhill(f32(-1.0, -1.0, -1.0))) - 1) < 1e-5
    assert field.downhill(f32(9.0, 0.0, 0.0)) == (0.0, 0.0, 0.0)


def test_a_target_inside_a_rock_is_reached_only_from_inside_it():
    rock = shoal.Obstacles(*meshes.box((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)))
    field = shoal.NavigationField(f32(-1, -1, -1), f32(1, 1, 1), 0.1, rock)
    assert field.sweep(f32(0.0, 0.0, 0.0))
    reached = np.isfinite(field.distances)
    assert reached.any() and np.all(np.abs(centres(field)[reached]) < 0.5)
    assert field.downhill(f32(0.8, 0.8, 0.8)) == (0.0, 0.0, 0.0)  # outside: no way in
    assert not field.sweep(f32(5.0, 0.0, 0.0))  # a target off the lattice: no field at all
    assert np.isinf(field.distances).all()


def test_bad_field_input():
    with pytest.raises(ValueError, match="navigation cell size must be positive"):
        shoal.NavigationField(f32(0, 0, 0), f32(1, 1, 1), 0.0)
    with pytest.raises(ValueError, match="lo <= hi"):
        shoal.NavigationField(f32(0, 0, 0), f32(-1, 1, 1), 0.1)
    with pytest.raises(ValueError, match=r"lo must have shape \(3,\)"):
        shoal.NavigationField(np.zeros(2, np.float32), f32(1, 1, 1), 0.1)
    field = shoal.NavigationField(f32(0, 0, 0), f32(1, 1, 1), 0.1)
    with pytest.raises(ValueError, match=r"max_pitch must be in \[0, pi/2\]"):
        field.sweep(f32(0.5, 0.5, 0.5), -0.1)
    with pytest.raises(ValueError, match="target must be finite"):
        field.sweep(f32(np.nan, 0.5, 0.5))
    with pytest.raises(ValueError, match="nav_cell_size"):
        shoal.SchoolParams(nav_cell_size=0.0)


def test_a_big_box_gets_bigger_cells():
    field = shoal.NavigationField(f32(-50, -50, -10), f32(50, 50, 10), 0.05)
    assert np.prod(field.shape) <= 2 ** 18 and field.cell_size > 0.05
