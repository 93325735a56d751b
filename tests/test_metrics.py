"""School order parameters against closed forms and brute force."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shoal
from shoal import metrics


def test_polarization_closed_forms():
    aligned = np.tile([[2.0, 0, 0]], (10, 1))
    assert metrics.polarization(aligned) == pytest.approx(1.0)
    opposed = np.array([[1.0, 0, 0], [-3.0, 0, 0]])
    assert metrics.polarization(opposed) == pytest.approx(0.0)
    right_angle = np.array([[1.0, 0, 0], [0, 5.0, 0]])
    assert metrics.polarization(right_angle) == pytest.approx(np.sqrt(2) / 2)
    frames = np.stack([aligned, -aligned])
    np.testing.assert_allclose(metrics.polarization(frames), [1.0, 1.0])


def test_milling_of_a_ring_and_of_a_parallel_school():
    angle = np.linspace(0, 2 * np.pi, 36, endpoint=False)
    ring = np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=1) * 3 + [5, -2, 1]
    tangent = np.stack([-np.sin(angle), np.cos(angle), np.zeros_like(angle)], axis=1)
    assert metrics.milling(ring, tangent) == pytest.approx(1.0)
    assert metrics.polarization(tangent) == pytest.approx(0.0, abs=1e-12)
    assert metrics.milling(ring, np.tile([[1.0, 0, 0]], (36, 1))) == pytest.approx(0.0, abs=1e-12)


def test_nearest_neighbour_distance_against_loops():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(50, 3))
    want = [min(np.linalg.norm(x[i] - x[j]) for j in range(50) if j != i) for i in range(50)]
    np.testing.assert_allclose(metrics.nearest_neighbour_distance(x), want)
    np.testing.assert_allclose(metrics.nearest_neighbour_distance(np.stack([x, 2 * x])), [want, 2 * np.array(want)])


def brute_force_nearest(x):
    """The readable oracle: every pair, in float64."""
    d2 = ((x[:, None, :] - x[None, :, :]) ** 2).sum(axis=-1)
    np.fill_diagonal(d2, np.inf)
    return np.sqrt(d2.min(axis=1))


def point_sets():
    rng = np.random.default_rng(3)
    yield "uniform cube", rng.random((1500, 3))
    yield "flattened gaussian", rng.normal(size=(1500, 3)) * [1.0, 0.1, 0.01]
    yield "plane", np.c_[rng.random((800, 2)), np.zeros(800)]
    yield "line", np.c_[rng.random(400), np.zeros((400, 2))]
    yield "pairs at one place", np.repeat(rng.random((300, 3)), 2, axis=0)
    yield "all at one place", np.zeros((6, 3)) + 7.5
    yield "two", np.array([[0.0, 0, 0], [1, 2, 2]])
    yield "far outlier", np.r_[rng.random((800, 3)), [[1e4, 5e3, -2e4]]]
    yield "spread over six decades", rng.random((2000, 3)) ** 8 * 1e6  # a periodic grid
    yield "not float32", rng.random((500, 3)) * 1e-3 + 1e3
    school = shoal.School(shoal.SchoolParams(count=1000, seed=2))
    school.advance(24)
    yield "a school", school.positions


@pytest.mark.parametrize("name, x", list(point_sets()), ids=[name for name, _ in point_sets()])
def test_nearest_neighbour_distance_equals_brute_force(name, x):
    # The grid search gives exactly what every pair gives, however the points are spread.
    x = np.asarray(x, dtype=np.float64)
    np.testing.assert_array_equal(metrics.nearest_neighbour_distance(x), brute_force_nearest(x))


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 300), st.floats(1e-3, 1e3), st.integers(0, 2**31 - 1), st.booleans())
def test_nearest_neighbour_distance_equals_brute_force_on_lattices(n, scale, seed, lattice):
    # Points on a coarse lattice (many ties and coincident points, where a grid search most
    # easily stops too soon) or scattered, at scales from a millimetre to a kilometre.
    rng = np.random.default_rng(seed)
    x = rng.integers(-3, 4, size=(n, 3)) * scale if lattice else rng.normal(size=(n, 3)) * scale
    x = x.astype(np.float64)
    np.testing.assert_array_equal(metrics.nearest_neighbour_distance(x), brute_force_nearest(x))


def test_metrics_reject_bad_input():
    with pytest.raises(ValueError, match=r"velocities must have shape \(N, 3\) or \(F, N, 3\), got \(4, 2\)"):
        metrics.polarization(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="positions and velocities must have the same shape"):
        metrics.milling(np.zeros((4, 3)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="finite"):
        metrics.polarization(np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="at least two fish"):
        metrics.nearest_neighbour_distance(np.zeros((1, 3)))
    with pytest.raises(TypeError, match=r"over_time takes a shoal.Trajectory .*got ndarray without body_lengths"):
        metrics.over_time(np.zeros((4, 5, 3)))
    # The core function directly.
    with pytest.raises(ValueError, match="at least two points, got 1"):
        shoal._core.nearest_neighbour_distances(np.zeros((1, 3)))
    with pytest.raises(ValueError, match=r"points must have shape \(N, 3\), got \(4, 2\)"):
        shoal._core.nearest_neighbour_distances(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="point 1 has a coordinate that is not finite"):
        shoal._core.nearest_neighbour_distances(np.array([[0.0, 0, 0], [1, np.inf, 1]]))


def test_default_school_is_polarized():
    traj = shoal.simulate(shoal.SchoolParams(count=100, seed=1), 24 * 10)
    assert metrics.polarization(traj.velocities[-24:]).min() > 0.9
