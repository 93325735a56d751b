"""School order parameters against closed forms and brute force."""

import numpy as np
import pytest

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


def test_metrics_reject_bad_input():
    with pytest.raises(ValueError, match=r"velocities must have shape \(N, 3\) or \(F, N, 3\), got \(4, 2\)"):
        metrics.polarization(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="positions and velocities must have the same shape"):
        metrics.milling(np.zeros((4, 3)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="finite"):
        metrics.polarization(np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="at least two fish"):
        metrics.nearest_neighbour_distance(np.zeros((1, 3)))


def test_default_school_is_polarized():
    traj = shoal.simulate(shoal.SchoolParams(count=100, seed=1), 24 * 10)
    assert metrics.polarization(traj.velocities[-24:]).min() > 0.9
