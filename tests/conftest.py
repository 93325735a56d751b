"""Shared fixtures: small schools that settle quickly, and the numpy reference model."""

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

import shoal  # noqa: E402


@pytest.fixture
def settled():
    """A school of 80 fish after two seconds: polarized, spaced, turning a little."""
    school = shoal.School(shoal.SchoolParams(count=80, seed=7))
    school.advance(48, 24.0)
    return school


def body_axes(positions, orientations, lengths):
    """Each fish's straight body axis, snout (+0.3 l along local +X) and tail tip (-0.7 l)."""
    w, u = orientations[:, :1], orientations[:, 1:]
    x_axis = np.broadcast_to(np.array([1.0, 0.0, 0.0]), u.shape)
    t = 2 * np.cross(u, x_axis)
    forward = x_axis + w * t + np.cross(u, t)
    return positions + 0.3 * lengths[:, None] * forward, positions - 0.7 * lengths[:, None] * forward


def segment_distances(p1, q1, p2, q2):
    """Closest distance between segments p1-q1 and p2-q2, row by row (Ericson, Real-Time
    Collision Detection, 5.1.9: the unconstrained closest points, clamped to the segments)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e = (d1 * d1).sum(1), (d2 * d2).sum(1)
    b, c, f = (d1 * d2).sum(1), (d1 * r).sum(1), (d2 * r).sum(1)
    denom = a * e - b * b
    s = np.where(denom > 1e-12 * a * e, np.clip((b * f - c * e) / np.where(denom > 0, denom, 1), 0, 1), 0.0)
    t = (b * s + f) / e
    s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0, 1)
    return np.linalg.norm(p1 + s[:, None] * d1 - p2 - t[:, None] * d2, axis=1)


def min_body_clearance(positions, orientations, lengths):
    """Smallest distance between two fish's body axes, in body lengths (of the pair's mean)."""
    positions, orientations, lengths = (np.asarray(a, dtype=np.float64) for a in (positions, orientations, lengths))
    snout, tail = body_axes(positions, orientations, lengths)
    i, j = np.triu_indices(len(positions), 1)
    # Two axes that come within reach must have centres within 0.7 + 0.7 body lengths.
    near = np.linalg.norm(positions[i] - positions[j], axis=1) < 1.5 * np.maximum(lengths[i], lengths[j])
    i, j = i[near], j[near]
    if len(i) == 0:
        return np.inf
    d = segment_distances(snout[i], tail[i], snout[j], tail[j])
    return float((d / (0.5 * (lengths[i] + lengths[j]))).min())
